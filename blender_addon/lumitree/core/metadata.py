"""The dataset's `transforms.json` (README.md, "Dataset"): building it and checking it.

The file is a superset of the nerfstudio / instant-ngp one: their keys (`w`, `h`, `fl_x`, `fl_y`,
`cx`, `cy`, `camera_angle_x`, `frames[].file_path`, `frames[].transform_matrix`) come first and
keep their meaning, and a `lumitree` block adds what they lack.
"""

from __future__ import annotations

import math
from typing import Any, Dict, List, Sequence

from .intrinsics import Intrinsics
from .rings import CameraPose

FORMAT_VERSION = 1

# Cycles writes 1e10 into Depth.Z where a ray hits nothing (Eevee writes 65504).
DEPTH_BACKGROUND_SENTINEL = 1.0e10

# Alpha at or above this marks a surface sample (with depth finite and below the sentinel).
ALPHA_THRESHOLD = 0.5

CONVENTIONS = {
    "transform_matrix": "camera-to-world, row-major 4x4; camera looks down -Z, +Y up "
                        "(Blender/OpenGL); world Z up; metres",
    "pixel_centre": "pixel (i, j) has its centre at (i + 0.5, j + 0.5); j grows downwards; "
                    "cx, cy are in that frame",
    "exr": "multilayer, 32-bit float, ZIP; channels found by suffix",
}


def frame_entry(index: int, pose: CameraPose, file_path: str) -> Dict[str, Any]:
    return {
        "file_path": file_path,
        "transform_matrix": [list(map(float, row)) for row in pose.cam_to_world],
        "split": pose.split,
        "kind": pose.kind,
        "ring": {
            "index": pose.ring_index,
            "elevation_deg": pose.elevation_deg,
            "azimuth_deg": pose.azimuth_deg,
            "radius": pose.radius_m,
        },
        "index": index,
    }


def build_transforms(intr: Intrinsics, frames: List[Dict[str, Any]], *, blender_version: str,
                     engine: str, samples: int, effects: Sequence[str],
                     light_paths: Dict[str, Any], render_bias: Dict[str, Any],
                     truth: Dict[str, Any], ring: Dict[str, Any],
                     channels: Dict[str, str]) -> Dict[str, Any]:
    return {
        "w": intr.w,
        "h": intr.h,
        "fl_x": intr.fl_x,
        "fl_y": intr.fl_y,
        "cx": intr.cx,
        "cy": intr.cy,
        "camera_angle_x": intr.camera_angle_x,
        "camera_angle_y": intr.camera_angle_y,
        "camera_model": "OPENCV",  # nerfstudio's name for a pinhole without distortion terms
        "k1": 0.0, "k2": 0.0, "p1": 0.0, "p2": 0.0,
        "frames": frames,
        "lumitree": {
            "format_version": FORMAT_VERSION,
            "blender_version": blender_version,
            "engine": engine,
            "samples": samples,
            "render_bias": render_bias,
            "depth": {
                "semantics": "planar",
                "units": "m",
                "channel_suffix": channels["depth"],
                "background_sentinel": DEPTH_BACKGROUND_SENTINEL,
            },
            "alpha_threshold": ALPHA_THRESHOLD,
            "color": "linear Rec.709, scene-referred",
            "channels": channels,
            "conventions": CONVENTIONS,
            "effects": {"simulated": list(effects), "light_paths": light_paths},
            "ring": ring,
            "truth": truth,
        },
    }


def _is_finite_number(x: Any) -> bool:
    return isinstance(x, (int, float)) and not isinstance(x, bool) and math.isfinite(x)


def validate_transforms(doc: Any) -> List[str]:
    """Every schema problem as 'field: message'; an empty list means the document is valid."""
    errors: List[str] = []
    if not isinstance(doc, dict):
        return ["<root>: expected an object"]
    for key in ("w", "h"):
        if not (isinstance(doc.get(key), int) and doc[key] > 0):
            errors.append(f"{key}: expected a positive integer")
    for key in ("fl_x", "fl_y", "cx", "cy", "camera_angle_x"):
        if not _is_finite_number(doc.get(key)):
            errors.append(f"{key}: expected a finite number")
    for key in ("fl_x", "fl_y"):
        if _is_finite_number(doc.get(key)) and doc[key] <= 0:
            errors.append(f"{key}: must be positive")
    lt = doc.get("lumitree")
    if not isinstance(lt, dict):
        errors.append("lumitree: expected an object")
    else:
        if lt.get("format_version") != FORMAT_VERSION:
            errors.append(f"lumitree.format_version: expected {FORMAT_VERSION}, "
                          f"got {lt.get('format_version')!r}")
        depth = lt.get("depth")
        if not isinstance(depth, dict) or depth.get("semantics") != "planar":
            errors.append("lumitree.depth.semantics: expected 'planar'")
        if not isinstance(lt.get("effects"), dict) or \
                not isinstance(lt["effects"].get("simulated"), list):
            errors.append("lumitree.effects.simulated: expected a list")
        if not isinstance(lt.get("truth"), dict):
            errors.append("lumitree.truth: expected an object")
    frames = doc.get("frames")
    if not isinstance(frames, list) or not frames:
        errors.append("frames: expected a non-empty list")
        return errors
    for i, fr in enumerate(frames):
        where = f"frames[{i}]"
        if not isinstance(fr, dict):
            errors.append(f"{where}: expected an object")
            continue
        if not isinstance(fr.get("file_path"), str) or not fr["file_path"]:
            errors.append(f"{where}.file_path: expected a non-empty string")
        if fr.get("split") not in ("train", "test"):
            errors.append(f"{where}.split: expected 'train' or 'test'")
        m = fr.get("transform_matrix")
        if not (isinstance(m, list) and len(m) == 4 and
                all(isinstance(r, list) and len(r) == 4 and all(map(_is_finite_number, r))
                    for r in m)):
            errors.append(f"{where}.transform_matrix: expected 4x4 finite numbers")
        ring = fr.get("ring")
        if not isinstance(ring, dict) or not all(
                _is_finite_number(ring.get(k)) for k in ("elevation_deg", "azimuth_deg", "radius")):
            errors.append(f"{where}.ring: expected elevation_deg, azimuth_deg, radius")
    # A shard of a capture (`render-dataset --shard`) may hold only held-out views.
    shard = lt.get("shard") if isinstance(lt, dict) else None
    if shard is None and not any(isinstance(f, dict) and f.get("split") == "train" for f in frames):
        errors.append("frames: no frame has split 'train'")
    return errors
