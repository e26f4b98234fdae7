"""Side-by-side comparison images and the PSNR of one view, with numpy only.

The PSNR follows native/metrics/image_metrics.h so that Blender shows the number `lumitree compare`
prints: both images composited over black, sRGB-encoded and clamped to [0, 1], over the covered
pixels (truth alpha >= 0.5 or a leaf drawn), peak 1, capped at 100 dB.
"""

from __future__ import annotations

import numpy as np

PSNR_CAP_DB = 100.0
# The heat map's full scale: an sRGB error of 0.25 (a quarter of the range) or more is white.
HEAT_FULL_SCALE = 0.25


def srgb_encode(linear: np.ndarray) -> np.ndarray:
    x = np.clip(linear, 0.0, 1.0)
    return np.where(x <= 0.0031308, 12.92 * x, 1.055 * np.power(x, 1.0 / 2.4) - 0.055)


def covered_mask(truth_alpha: np.ndarray, render_alpha: np.ndarray) -> np.ndarray:
    return (truth_alpha >= 0.5) | (render_alpha > 0.0)


def psnr_db(truth_rgb: np.ndarray, render_rgb: np.ndarray, mask: np.ndarray) -> float:
    """PSNR over the masked pixels of two HxWx3 linear images already composited over black."""
    if truth_rgb.shape != render_rgb.shape:
        raise ValueError(f"image sizes differ: {truth_rgb.shape} vs {render_rgb.shape}")
    if not mask.any():
        return PSNR_CAP_DB
    d = srgb_encode(truth_rgb)[mask] - srgb_encode(render_rgb)[mask]
    mse = float(np.mean(d * d))
    if mse <= 10.0 ** (-PSNR_CAP_DB / 10.0):
        return PSNR_CAP_DB
    return -10.0 * np.log10(mse)


def error_heatmap(truth_rgb: np.ndarray, render_rgb: np.ndarray, mask: np.ndarray) -> np.ndarray:
    """HxWx4 linear RGBA: per-pixel mean absolute sRGB error, black -> red -> yellow -> white at
    HEAT_FULL_SCALE; uncovered pixels are transparent."""
    err = np.mean(np.abs(srgb_encode(truth_rgb) - srgb_encode(render_rgb)), axis=2)
    t = np.clip(err / HEAT_FULL_SCALE, 0.0, 1.0) * 3.0
    rgba = np.zeros(err.shape + (4,), dtype=np.float32)
    rgba[..., 0] = np.clip(t, 0.0, 1.0)
    rgba[..., 1] = np.clip(t - 1.0, 0.0, 1.0)
    rgba[..., 2] = np.clip(t - 2.0, 0.0, 1.0)
    rgba[..., 3] = mask.astype(np.float32)
    return rgba
