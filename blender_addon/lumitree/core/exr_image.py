"""Reading EXR pixels with OpenImageIO's Python module (Debian's python3-openimageio, which
Debian's Blender sees). Channels are found by suffix, as the dataset contract says."""

from __future__ import annotations

from typing import Dict

import numpy as np


class ExrError(ValueError):
    """An EXR that cannot be read; the message names the file."""


def read_channels(path: str) -> Dict[str, np.ndarray]:
    """{channel name: HxW float32}, e.g. 'ViewLayer.Combined.R' or 'R'."""
    try:
        import OpenImageIO as oiio
    except ImportError:
        raise ExrError(f"{path}: reading EXR needs OpenImageIO's Python module "
                       "(apt-get install python3-openimageio)") from None
    inp = oiio.ImageInput.open(path)
    if inp is None:
        raise ExrError(f"{path}: cannot read: {oiio.geterror().strip()}")
    try:
        spec = inp.spec()
        pixels = inp.read_image(oiio.FLOAT)
    finally:
        inp.close()
    if pixels is None:
        raise ExrError(f"{path}: cannot read pixels")
    pixels = np.asarray(pixels, dtype=np.float32).reshape(spec.height, spec.width, -1)
    return {name: pixels[:, :, i] for i, name in enumerate(spec.channelnames)}


def find(channels: Dict[str, np.ndarray], suffix: str, path: str) -> np.ndarray:
    """The one channel named `suffix` or ending in `.suffix`."""
    hits = [n for n in channels if n == suffix or n.endswith("." + suffix)]
    if len(hits) != 1:
        found = ", ".join(hits) or "none"
        raise ExrError(f"{path}: channel '*{suffix}': found {len(hits)} ({found})")
    return channels[hits[0]]


def rgba(path: str, layer: str = "") -> np.ndarray:
    """HxWx4 linear RGBA of `layer` ('Combined' for the dataset, '' for a lumitree render)."""
    ch = read_channels(path)
    prefix = layer + "." if layer else ""
    return np.stack([find(ch, prefix + c, path) for c in "RGBA"], axis=2)
