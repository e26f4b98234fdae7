"""Images for the report: sRGB previews, error heat maps and Yee failure maps of test views."""

import numpy as np
import OpenImageIO as oiio
from lumitree.core.compare import srgb_encode


def read_rgba(path):
    """Linear RGBA float array (H, W, 4) of an EXR; channels found by suffix."""
    inp = oiio.ImageInput.open(str(path))
    if inp is None:
        raise RuntimeError(f"{path}: {oiio.geterror()}")
    spec = inp.spec()
    px = inp.read_image("float")
    inp.close()
    names = list(spec.channelnames)

    def channel(suffix, flat):
        for i, n in enumerate(names):
            if n.endswith("." + suffix) or n == suffix or n == flat:
                return px[:, :, i]
        return None

    rgba = [channel(f"Combined.{c}", c) for c in "RGBA"]
    if rgba[3] is None:
        rgba[3] = np.ones_like(rgba[0])
    return np.stack(rgba, axis=-1).astype(np.float32)


def srgb(linear):
    """sRGB-encoded [0, 1] (lumitree.core.compare's encoding), NaN read as 0."""
    return srgb_encode(np.nan_to_num(linear))


def write_png(path, rgb01):
    h, w = rgb01.shape[:2]
    out = oiio.ImageOutput.create(str(path))
    spec = oiio.ImageSpec(w, h, 3, "uint8")
    out.open(str(path), spec)
    out.write_image(np.ascontiguousarray((np.clip(rgb01, 0, 1) * 255 + 0.5).astype(np.uint8)))
    out.close()


def heat(value01):
    """Black -> red -> yellow -> white colour map of a [0, 1] array."""
    v = np.clip(value01, 0, 1)[..., None]
    return np.concatenate([np.clip(3 * v, 0, 1), np.clip(3 * v - 1, 0, 1),
                           np.clip(3 * v - 2, 0, 1)], -1)


def yee_tile_failures(truth_lin, render_lin, tile=8):
    """Yee's metric per tile: 1 where OpenImageIO's compare_Yee fails any pixel of the tile. OIIO
    returns only a count, so the map is computed tile by tile (ROI); a tile-level map, stated so
    in the report."""
    h, w = truth_lin.shape[:2]
    a = oiio.ImageBuf(np.ascontiguousarray(truth_lin[..., :3]))
    b = oiio.ImageBuf(np.ascontiguousarray(render_lin[..., :3]))
    out = np.zeros((h, w), np.float32)
    for y in range(0, h, tile):
        for x in range(0, w, tile):
            roi = oiio.ROI(x, min(x + tile, w), y, min(y + tile, h), 0, 1, 0, 3)
            res = oiio.CompareResults()
            oiio.ImageBufAlgo.compare_Yee(a, b, res, 100.0, 45.0, roi)
            if res.nfail:
                out[y:y + tile, x:x + tile] = 1.0
    return out


def view_grid(truth_exr, render_exr, prefix):
    """Writes PREFIX_truth.png, _render.png, _error.png, _yee.png; returns their paths."""
    t = read_rgba(truth_exr)
    r = read_rgba(render_exr)
    ts, rs = srgb(t[..., :3]), srgb(r[..., :3])
    err = np.abs(ts - rs).mean(-1)
    paths = {k: f"{prefix}_{k}.png" for k in ("truth", "render", "error", "yee")}
    write_png(paths["truth"], ts)
    write_png(paths["render"], rs)
    write_png(paths["error"], heat(err / 0.25))  # full scale at 0.25 mean sRGB difference
    write_png(paths["yee"], heat(yee_tile_failures(t, r)))
    return paths
