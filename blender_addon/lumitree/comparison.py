"""One test view side by side in the Image Editor: the Cycles ground truth, lumitree's render and
an error heat map, with the view's metrics (README.md, "Back into Blender")."""

from __future__ import annotations

import json
import os
from dataclasses import dataclass
from typing import Optional

import bpy
import numpy as np

from .core import compare, exr_image
from .importer import ImportFailure, frame_exr_path, read_transforms

IMAGE_TRUTH = "lumitree truth"
IMAGE_RENDER = "lumitree render"
IMAGE_ERROR = "lumitree error"


@dataclass
class ViewComparison:
    label: str
    psnr_db: float                      # computed here, as `lumitree compare` defines it
    ssim: Optional[float] = None        # from the metrics JSON, when there is one
    highlight_psnr_db: Optional[float] = None
    yee_fail_fraction: Optional[float] = None


def _to_image(name: str, rgba: np.ndarray) -> bpy.types.Image:
    h, w = rgba.shape[:2]
    img = bpy.data.images.get(name)
    if img is not None and (img.size[0] != w or img.size[1] != h):
        bpy.data.images.remove(img)
        img = None
    if img is None:
        img = bpy.data.images.new(name, w, h, alpha=True, float_buffer=True)
    # Blender's image rows run bottom to top.
    img.pixels.foreach_set(np.ascontiguousarray(rgba[::-1], dtype=np.float32).ravel())
    img.update()
    return img


def test_frames(doc: dict):
    return [(i, f) for i, f in enumerate(doc["frames"]) if f.get("split") == "test"]


def show(dataset_dir: str, renders_dir: str, test_index: int,
         metrics_json: Optional[str] = None) -> ViewComparison:
    doc = read_transforms(dataset_dir)
    tests = test_frames(doc)
    if not tests:
        raise ImportFailure(f"{dataset_dir}/transforms.json: no frame with split 'test'")
    if not 0 <= test_index < len(tests):
        raise ImportFailure(f"test view {test_index} out of range: the dataset has {len(tests)}")
    _, frame = tests[test_index]
    truth_path = frame_exr_path(dataset_dir, frame)
    render_path = os.path.splitext(os.path.join(renders_dir, frame["file_path"]))[0] + ".exr"
    if not os.path.isfile(render_path):
        raise ImportFailure(f"{render_path}: missing render (run lumitree render --split test)")
    try:
        truth = exr_image.rgba(truth_path, "Combined")
        render = exr_image.rgba(render_path)
    except exr_image.ExrError as e:
        raise ImportFailure(str(e)) from None
    if truth.shape != render.shape:
        raise ImportFailure(f"{render_path}: size {render.shape[1]}x{render.shape[0]} differs "
                            f"from the truth's {truth.shape[1]}x{truth.shape[0]}")
    mask = compare.covered_mask(truth[..., 3], render[..., 3])
    psnr = compare.psnr_db(truth[..., :3], render[..., :3], mask)
    result = ViewComparison(frame["file_path"], psnr)
    _to_image(IMAGE_TRUTH, truth)
    _to_image(IMAGE_RENDER, render)
    _to_image(IMAGE_ERROR, compare.error_heatmap(truth[..., :3], render[..., :3], mask))
    if metrics_json and os.path.isfile(metrics_json):
        with open(metrics_json, encoding="utf-8") as f:
            views = json.load(f).get("views", [])
        hit = next((v for v in views if v.get("file") == frame["file_path"]), None)
        if hit:
            result.ssim = hit.get("ssim")
            result.highlight_psnr_db = hit.get("highlight_psnr")
            result.yee_fail_fraction = hit.get("yee_fail_fraction")
    return result
