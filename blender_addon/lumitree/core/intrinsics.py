"""Pinhole intrinsics in pixels from Blender's camera parameters.

Blender fits the sensor to one image axis (`sensor_fit`): AUTO fits `sensor_width` to the larger
image dimension, HORIZONTAL fits `sensor_width` to the width, VERTICAL fits `sensor_height` to the
height. Lens shift is a fraction of that fitted dimension. Pixel (i, j) has its centre at
(i + 0.5, j + 0.5) with j growing downwards, so with no shift the principal point is (W/2, H/2).
Square pixels only (pixel aspect 1): other aspects are refused by `check_pixel_aspect`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass


@dataclass(frozen=True)
class Intrinsics:
    w: int
    h: int
    fl_x: float  # focal length in pixels
    fl_y: float
    cx: float    # principal point, pixels, origin at the top-left image corner
    cy: float

    @property
    def camera_angle_x(self) -> float:
        return 2.0 * math.atan(self.w / (2.0 * self.fl_x))

    @property
    def camera_angle_y(self) -> float:
        return 2.0 * math.atan(self.h / (2.0 * self.fl_y))


def intrinsics_from_blender(lens_mm: float, sensor_width_mm: float, sensor_height_mm: float,
                            sensor_fit: str, width_px: int, height_px: int,
                            shift_x: float = 0.0, shift_y: float = 0.0) -> Intrinsics:
    if width_px <= 0 or height_px <= 0:
        raise ValueError(f"resolution must be positive (got {width_px}x{height_px})")
    if lens_mm <= 0.0:
        raise ValueError(f"lens must be positive (got {lens_mm} mm)")
    fit = sensor_fit.upper()
    if fit == "AUTO":
        fit = "HORIZONTAL" if width_px >= height_px else "VERTICAL"
        sensor_mm = sensor_width_mm  # AUTO always uses sensor_width, on either axis
    elif fit == "HORIZONTAL":
        sensor_mm = sensor_width_mm
    elif fit == "VERTICAL":
        sensor_mm = sensor_height_mm
    else:
        raise ValueError(f"unknown sensor_fit {sensor_fit!r}")
    if sensor_mm <= 0.0:
        raise ValueError(f"sensor size must be positive (got {sensor_mm} mm)")
    fitted_px = width_px if fit == "HORIZONTAL" else height_px
    focal_px = lens_mm / sensor_mm * fitted_px
    # A positive shift moves the view window right/up, so the optical axis appears left/down.
    cx = width_px / 2.0 - shift_x * fitted_px
    cy = height_px / 2.0 + shift_y * fitted_px
    return Intrinsics(width_px, height_px, focal_px, focal_px, cx, cy)


def check_pixel_aspect(aspect_x: float, aspect_y: float) -> None:
    if abs(aspect_x - aspect_y) > 1e-9 * max(aspect_x, aspect_y):
        raise ValueError(f"only square pixels are supported (pixel aspect {aspect_x}:{aspect_y})")


@dataclass(frozen=True)
class BlenderCamera:
    lens_mm: float
    sensor_width_mm: float
    sensor_fit: str
    shift_x: float
    shift_y: float


def blender_from_intrinsics(intr: Intrinsics, sensor_width_mm: float = 36.0) -> BlenderCamera:
    """The inverse of `intrinsics_from_blender` with a HORIZONTAL fit (the dataset's cameras
    imported back into Blender). Square pixels only: fl_x must equal fl_y."""
    if intr.w <= 0 or intr.h <= 0 or intr.fl_x <= 0.0:
        raise ValueError(f"intrinsics must be positive (w {intr.w}, h {intr.h}, fl_x {intr.fl_x})")
    if abs(intr.fl_x - intr.fl_y) > 1e-6 * intr.fl_x:
        raise ValueError(f"only square pixels are supported (fl_x {intr.fl_x}, fl_y {intr.fl_y})")
    return BlenderCamera(lens_mm=intr.fl_x * sensor_width_mm / intr.w,
                         sensor_width_mm=sensor_width_mm, sensor_fit="HORIZONTAL",
                         shift_x=(intr.w / 2.0 - intr.cx) / intr.w,
                         shift_y=(intr.cy - intr.h / 2.0) / intr.w)
