"""Reading the dataset's EXRs for verification, with OpenImageIO's Python binding."""
import numpy as np
import OpenImageIO as oiio


def channels(path):
    """{suffix after the layer name: HxW float32 array}, e.g. 'Depth.Z', 'Combined.A'."""
    inp = oiio.ImageInput.open(path)
    assert inp is not None, oiio.geterror()
    spec = inp.spec()
    pixels = inp.read_image(oiio.FLOAT)
    inp.close()
    return {name.split(".", 1)[1]: np.asarray(pixels[:, :, i])
            for i, name in enumerate(spec.channelnames)}


def unproject(doc, frame, depth):
    """World points of every pixel from planar depth, with transforms.json alone."""
    h, w = depth.shape
    fl_x = frame.get("fl_x", doc["fl_x"])
    fl_y = frame.get("fl_y", doc["fl_y"])
    cx = frame.get("cx", doc["cx"])
    cy = frame.get("cy", doc["cy"])
    j, i = np.mgrid[0:h, 0:w]
    x = (i + 0.5 - cx) / fl_x * depth
    y = -(j + 0.5 - cy) / fl_y * depth
    cam = np.stack([x, y, -depth, np.ones_like(depth)], axis=-1).astype(np.float64)
    return (cam @ np.asarray(frame["transform_matrix"]).T)[..., :3]
