"""Side by side: cameras, raw samples, comparison images and the Cycles render of the imported
cloud against `lumitree render` (fixtures from build_fixtures.py)."""
import json
import os

import bpy
import numpy as np
import pytest

from lumitree import comparison, nodes
from lumitree.core import compare, exr_image
from lumitree.core.intrinsics import intrinsics_from_blender
from test_import import _render, _render_setup


def _doc(fixtures):
    with open(os.path.join(fixtures, "dataset", "transforms.json")) as f:
        return json.load(f)


def test_cameras_reproduce_the_dataset_poses_and_intrinsics(addon, fixtures):
    doc = _doc(fixtures)
    dataset = os.path.join(fixtures, "dataset")
    assert bpy.ops.lumitree.import_cameras(dataset=dataset) == {"FINISHED"}
    cams = [o for o in bpy.data.objects if o.type == "CAMERA"]
    assert len(cams) == len(doc["frames"])
    scene = bpy.context.scene
    for obj in cams:
        frame = doc["frames"][obj["lumitree_frame"]]
        np.testing.assert_allclose(np.array(obj.matrix_world), frame["transform_matrix"],
                                   atol=1e-6)
        c = obj.data
        intr = intrinsics_from_blender(c.lens, c.sensor_width, c.sensor_height, c.sensor_fit,
                                       scene.render.resolution_x, scene.render.resolution_y,
                                       c.shift_x, c.shift_y)
        for key in ("fl_x", "fl_y", "cx", "cy"):
            assert getattr(intr, key) == pytest.approx(frame.get(key, doc[key]), rel=1e-6), key


def test_raw_samples_lie_on_the_scene(addon, fixtures):
    dataset = os.path.join(fixtures, "dataset")
    assert bpy.ops.lumitree.import_samples(dataset=dataset, stride=2, max_views=3) == {"FINISHED"}
    obj = bpy.data.objects["raw samples"]
    n = len(obj.data.vertices)
    assert n > 100
    co = np.empty(3 * n, np.float32)
    obj.data.vertices.foreach_get("co", co)
    co = co.reshape(n, 3)
    # glossy_spheres: unit spheres on a floor at z = 0 (the floor is 12 m wide).
    assert co[:, 2].min() > -1e-3 and co[:, 2].max() < 2.1
    assert np.abs(co[:, :2]).max() < 6.01


def test_comparison_images_and_psnr_match_lumitree_compare(addon, fixtures):
    p = bpy.context.scene.lumitree_compare
    p.dataset = os.path.join(fixtures, "dataset")
    p.output_dir = fixtures
    with open(os.path.join(fixtures, "metrics.json")) as f:
        views = json.load(f)["views"]
    for index in (0, len(views) - 1):
        assert bpy.ops.lumitree.show_comparison(test_view=index) == {"FINISHED"}
        native = next(v for v in views if v["file"] == p.shown_view)
        # The same definition in numpy and in C++: measured to agree within 1e-6 dB.
        assert p.psnr_db == pytest.approx(native["psnr"], abs=1e-3)
        assert p.ssim == pytest.approx(native["ssim"], abs=1e-6)
        for name in (comparison.IMAGE_TRUTH, comparison.IMAGE_RENDER, comparison.IMAGE_ERROR):
            img = bpy.data.images[name]
            assert tuple(img.size) == (64, 64)
    heat = np.empty(64 * 64 * 4, np.float32)
    bpy.data.images[comparison.IMAGE_ERROR].pixels.foreach_get(heat)
    assert np.all(np.isfinite(heat)) and heat.reshape(-1, 4)[:, 3].max() == 1.0


def test_out_of_range_view_is_reported(addon, fixtures):
    p = bpy.context.scene.lumitree_compare
    p.dataset = os.path.join(fixtures, "dataset")
    p.output_dir = fixtures
    with pytest.raises(RuntimeError, match="out of range"):
        bpy.ops.lumitree.show_comparison(test_view=999)


def test_cycles_render_of_the_imported_cloud_matches_lumitree_render(addon, fixtures, tmp_path):
    """Every test view, rendered by Cycles from the imported points (their surfels as discs, live
    material) and by `lumitree render`, compared over the pixels both cover fully."""
    doc = _doc(fixtures)
    assert bpy.ops.lumitree.import_model(filepath=os.path.join(fixtures, "model.ply"),
                                         display=nodes.DISPLAY_DISCS) == {"FINISHED"}
    bpy.ops.lumitree.import_cameras(dataset=os.path.join(fixtures, "dataset"))
    scene = bpy.context.scene
    _render_setup(scene, doc["w"], doc["h"], samples=4)
    psnrs = []
    for obj in [o for o in bpy.data.objects if o.get("lumitree_split") == "test"]:
        frame = doc["frames"][obj["lumitree_frame"]]
        scene.camera = obj
        cyc = _render(scene, str(tmp_path / f"{obj.name}.exr"))
        ref = exr_image.rgba(os.path.join(fixtures, "render",
                                          os.path.splitext(frame["file_path"])[0] + ".exr"))
        both = (cyc[..., 3] > 0.99) & (ref[..., 3] > 0.99)
        # Both draw the surfels, as discs and as rectangles, so they cover nearly the same pixels.
        assert both.sum() > 0.8 * (ref[..., 3] > 0).sum(), obj.name
        psnrs.append(compare.psnr_db(cyc[..., :3], ref[..., :3], both))
    assert len(psnrs) == 8
    print(f"Cycles vs lumitree render, PSNR per test view: {[float(round(p, 2)) for p in psnrs]}, "
          f"mean {np.mean(psnrs):.2f} dB")
    # Measured at 64 px, 4 samples: 23.8 to 28.7 dB per view, 27.5 dB on average (Mesh to Points
    # spheres gave 23.9 on average). What differs is the shape (discs against rectangles), the
    # colour term across a surfel, which the material leaves out, and the direction the highlight
    # is evaluated for (the centre's against the pixel's); test_live_material_evaluates_
    # background_plus_lobes_exactly pins the shading itself to 1e-4.
    assert min(psnrs) > 21.0, psnrs
    assert np.mean(psnrs) > 26.0, psnrs
