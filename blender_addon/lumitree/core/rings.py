"""Camera rings around a target: where the train and test cameras sit and how they aim.

Everything here is plain Python (no bpy, no numpy) so that it is tested with pytest alone.
World frame: Blender's, Z up, metres. Camera frame: Blender/OpenGL, the camera looks down its
-Z axis with +Y up, so a camera-to-world matrix has columns (right, up, -forward, eye).

The seed thesis (section 2.3, fig. 2.5) shoots 64 images, eight per row; a "row" is a ring here.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import List, Sequence, Tuple

Vec3 = Tuple[float, float, float]
Mat4 = List[List[float]]


@dataclass(frozen=True)
class RingSettings:
    rings: int = 8                   # number of elevation rings
    per_ring: int = 8                # cameras per ring
    elevation_min_deg: float = 10.0  # lowest ring, degrees above the target's horizontal plane
    elevation_max_deg: float = 70.0  # highest ring
    stagger_deg: float | None = None  # azimuth offset added per ring; None = half a camera step
    test_views: int = 8              # held-out views, half interpolation, half extrapolation
    # Test views below the rings stay at or above this elevation: a scene standing on a ground
    # plane is not judged from underneath the plane, where no train view looked.
    extrapolation_floor_deg: float = 0.0

    def check(self) -> List[str]:
        """Returns one message per invalid field; empty when the settings are usable."""
        errors = []
        if self.rings < 1:
            errors.append(f"rings must be >= 1 (got {self.rings})")
        if self.per_ring < 1:
            errors.append(f"per_ring must be >= 1 (got {self.per_ring})")
        if not -90.0 <= self.elevation_min_deg <= self.elevation_max_deg <= 90.0:
            errors.append("elevation range must satisfy -90 <= min <= max <= 90 "
                          f"(got {self.elevation_min_deg}..{self.elevation_max_deg})")
        if self.test_views < 0:
            errors.append(f"test_views must be >= 0 (got {self.test_views})")
        return errors

    @property
    def azimuth_step_deg(self) -> float:
        return 360.0 / self.per_ring

    @property
    def stagger(self) -> float:
        return self.azimuth_step_deg / 2.0 if self.stagger_deg is None else self.stagger_deg

    @property
    def elevation_step_deg(self) -> float:
        if self.rings == 1:
            return 0.0
        return (self.elevation_max_deg - self.elevation_min_deg) / (self.rings - 1)


@dataclass(frozen=True)
class CameraPose:
    split: str            # "train" or "test"
    kind: str             # "ring", "interpolation" or "extrapolation"
    ring_index: int       # ring number for train views, -1 for test views
    elevation_deg: float
    azimuth_deg: float
    radius_m: float
    cam_to_world: Mat4    # 4x4 row-major, Blender camera axes


def _sub(a: Sequence[float], b: Sequence[float]) -> Vec3:
    return (a[0] - b[0], a[1] - b[1], a[2] - b[2])


def _cross(a: Sequence[float], b: Sequence[float]) -> Vec3:
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


def _dot(a: Sequence[float], b: Sequence[float]) -> float:
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


def _normalize(a: Sequence[float]) -> Vec3:
    n = math.sqrt(_dot(a, a))
    if n == 0.0:
        raise ValueError("cannot normalise a zero vector")
    return (a[0] / n, a[1] / n, a[2] / n)


def look_at(eye: Sequence[float], target: Sequence[float],
            up_hint: Sequence[float] = (0.0, 0.0, 1.0)) -> Mat4:
    """Camera-to-world matrix of a camera at `eye` looking at `target`.

    The camera's up vector is `up_hint` made orthogonal to the view axis. When the view axis is
    (nearly) parallel to the hint, as for a camera straight above the target with the world +Z
    hint, the cross product vanishes; we then fall back to the world axis least aligned with the
    view axis, so the matrix is always a proper rotation (never NaN, never a flip of handedness).
    """
    forward = _normalize(_sub(target, eye))
    right = _cross(forward, up_hint)
    # 1e-6 in sin(angle): below it the cross product has lost ~all significant digits in float32.
    if math.sqrt(_dot(right, right)) < 1e-6:
        axes = [(1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0)]
        fallback = min(axes, key=lambda a: abs(_dot(a, forward)))
        right = _cross(forward, fallback)
    right = _normalize(right)
    up = _cross(right, forward)
    back = (-forward[0], -forward[1], -forward[2])
    return [
        [right[0], up[0], back[0], eye[0]],
        [right[1], up[1], back[1], eye[1]],
        [right[2], up[2], back[2], eye[2]],
        [0.0, 0.0, 0.0, 1.0],
    ]


def spherical_to_world(target: Sequence[float], radius: float, elevation_deg: float,
                       azimuth_deg: float) -> Vec3:
    el = math.radians(elevation_deg)
    az = math.radians(azimuth_deg)
    return (target[0] + radius * math.cos(el) * math.cos(az),
            target[1] + radius * math.cos(el) * math.sin(az),
            target[2] + radius * math.sin(el))


def orbit_pose(target: Sequence[float], radius: float, elevation_deg: float, azimuth_deg: float,
               split: str, kind: str, ring_index: int) -> CameraPose:
    """A camera on the sphere around `target`, aimed at it.

    The up hint is the tangent of increasing elevation, which is continuous through the poles
    (at +90 deg it points away from the azimuth), so cameras straight above stay well defined and
    keep the roll a ring camera at that azimuth would have.
    """
    eye = spherical_to_world(target, radius, elevation_deg, azimuth_deg)
    el = math.radians(elevation_deg)
    az = math.radians(azimuth_deg)
    up_hint = (-math.sin(el) * math.cos(az), -math.sin(el) * math.sin(az), math.cos(el))
    return CameraPose(split, kind, ring_index, elevation_deg, azimuth_deg, radius,
                      look_at(eye, target, up_hint))


def ring_poses(settings: RingSettings, target: Sequence[float], radius: float) -> List[CameraPose]:
    """The train cameras: `rings` elevations, evenly spaced, `per_ring` azimuths each, each ring
    rotated by the stagger so that the rings do not line up in azimuth."""
    poses = []
    for k in range(settings.rings):
        elevation = settings.elevation_min_deg + k * settings.elevation_step_deg
        for j in range(settings.per_ring):
            azimuth = (j * settings.azimuth_step_deg + k * settings.stagger) % 360.0
            poses.append(orbit_pose(target, radius, elevation, azimuth, "train", "ring", k))
    return poses


def held_out_poses(settings: RingSettings, target: Sequence[float],
                   radius: float) -> List[CameraPose]:
    """Held-out cameras. The first half lie between the rings (midway in elevation and in azimuth
    between neighbouring train cameras): interpolation. The rest lie outside the rings' elevation
    range, alternately above and below, by one ring step (at least 10 deg), clamped to the pole
    above and to `extrapolation_floor_deg` below (halving the step while it would cross it):
    extrapolation, where the thesis (chapter 5) reports bright patches."""
    count = settings.test_views
    n_interp = (count + 1) // 2
    poses = []
    gap = settings.elevation_step_deg
    for t in range(n_interp):
        # Spread over the gaps between rings: view t sits in gap k, evenly from bottom to top.
        k = math.floor((t + 0.5) * (settings.rings - 1) / n_interp) if settings.rings > 1 else 0
        elevation = settings.elevation_min_deg + (k + 0.5 if settings.rings > 1 else 0.0) * gap
        # Golden-ratio slots spread the views around without repeating one. Within a slot, the
        # azimuth is midway between the cameras of ring k and those of ring k + 1, which the
        # stagger has rotated relative to each other.
        slot = math.floor((t * 0.6180339887498949 % 1.0) * settings.per_ring)
        step = settings.azimuth_step_deg
        stagger_in_step = settings.stagger % step
        azimuth = (slot * step + k * settings.stagger + (stagger_in_step + step) / 2.0) % 360.0
        poses.append(orbit_pose(target, radius, elevation, azimuth, "test", "interpolation", -1))
    out_step = max(gap, 10.0)
    for t in range(count - n_interp):
        above = t % 2 == 0
        level = t // 2 + 1
        if above:
            elevation = min(90.0, settings.elevation_max_deg + level * out_step)
        else:
            floor = min(settings.extrapolation_floor_deg, settings.elevation_min_deg)
            room = settings.elevation_min_deg - floor
            # Below the rings, levels approach the floor: step, then half the remaining room...
            elevation = settings.elevation_min_deg - min(level * out_step,
                                                         room * (1 - 0.5 ** level))
            elevation = max(-90.0, elevation)
        azimuth = (t * 137.50776405003785 + 0.25 * settings.azimuth_step_deg) % 360.0
        poses.append(orbit_pose(target, radius, elevation, azimuth, "test", "extrapolation", -1))
    return poses


def framing_radius(bounds_min: Sequence[float], bounds_max: Sequence[float],
                   fov_min_rad: float, margin: float = 1.15) -> Tuple[Vec3, float]:
    """Target and camera distance that keep the bounding sphere of the box inside the narrower
    field of view from every direction: distance = r / sin(fov / 2), times a margin."""
    centre = tuple((a + b) / 2.0 for a, b in zip(bounds_min, bounds_max))
    half = _sub(bounds_max, centre)
    r = math.sqrt(_dot(half, half))
    if r <= 0.0:
        raise ValueError("scene bounds are empty")
    return centre, margin * r / math.sin(fov_min_rad / 2.0)


def subject_bounds(boxes: Sequence[Tuple[Vec3, Vec3]], flat_ratio: float = 0.02):
    """Bounds of the objects that are the subject of the capture.

    A ground plane is wide and flat and would pull the target down and the radius out. Boxes whose
    smallest extent is below `flat_ratio` of their largest are left out, unless that leaves
    nothing (a scene that is only a plane). Returns (min, max) or None for no boxes.
    """
    if not boxes:
        return None

    def is_flat(box):
        ext = _sub(box[1], box[0])
        return min(ext) <= flat_ratio * max(ext) and max(ext) > 0.0

    chosen = [b for b in boxes if not is_flat(b)] or list(boxes)
    lo = tuple(min(b[0][i] for b in chosen) for i in range(3))
    hi = tuple(max(b[1][i] for b in chosen) for i in range(3))
    return lo, hi
