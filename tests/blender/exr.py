"""Reading the dataset's EXRs for verification: the add-on's own readers (lumitree.core), keyed
the way these tests look channels up."""
from lumitree.core.exr_image import read_channels
from lumitree.core.samples import unproject  # noqa: F401  (world points from transforms.json alone)


def channels(path):
    """{suffix after the layer name: HxW float32 array}, e.g. 'Depth.Z', 'Combined.A'."""
    return {name.split(".", 1)[1]: values for name, values in read_channels(path).items()}
