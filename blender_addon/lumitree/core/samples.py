"""The raw samples of a dataset as world points (README.md, "Dataset"'s unprojection, in numpy):
pixel (i, j) with planar depth d lies at ((i + 0.5 - cx) / fl_x * d, -(j + 0.5 - cy) / fl_y * d,
-d) in the camera frame (looking down -Z, +Y up), then transform_matrix takes it to the world."""

from __future__ import annotations

import numpy as np

from .metadata import ALPHA_THRESHOLD, DEPTH_BACKGROUND_SENTINEL


def unproject(doc: dict, frame: dict, depth_m: np.ndarray) -> np.ndarray:
    """HxWx3 world points (metres) of every pixel of one view."""
    h, w = depth_m.shape
    fl_x = float(frame.get("fl_x", doc["fl_x"]))
    fl_y = float(frame.get("fl_y", doc["fl_y"]))
    cx = float(frame.get("cx", doc["cx"]))
    cy = float(frame.get("cy", doc["cy"]))
    j, i = np.mgrid[0:h, 0:w]
    cam = np.stack([(i + 0.5 - cx) / fl_x * depth_m, -(j + 0.5 - cy) / fl_y * depth_m, -depth_m,
                    np.ones_like(depth_m)], axis=-1).astype(np.float64)
    return (cam @ np.asarray(frame["transform_matrix"], dtype=np.float64).T)[..., :3]


def surface_mask(depth_m: np.ndarray, alpha: np.ndarray) -> np.ndarray:
    return ((alpha >= ALPHA_THRESHOLD) & np.isfinite(depth_m) & (depth_m > 0.0) &
            (depth_m < 0.5 * DEPTH_BACKGROUND_SENTINEL))


def subsampled(doc: dict, frame: dict, depth_m: np.ndarray, rgba: np.ndarray, stride: int):
    """(N x 3 positions, N x 3 linear colours, un-premultiplied) of every `stride`-th pixel in x
    and y that shows a surface."""
    if stride < 1:
        raise ValueError(f"stride must be at least 1 (got {stride})")
    points = unproject(doc, frame, depth_m)[::stride, ::stride]
    keep = surface_mask(depth_m, rgba[..., 3])[::stride, ::stride]
    alpha = np.maximum(rgba[::stride, ::stride, 3:4][keep], 1e-6)
    colour = rgba[::stride, ::stride, :3][keep] / alpha
    return points[keep].astype(np.float32), colour.astype(np.float32)
