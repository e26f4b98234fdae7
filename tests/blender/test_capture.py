import json
import math
import os
import random
import runpy

import bpy
import numpy as np
import pytest

from exr import channels, unproject
from lumitree.capture import CaptureError, CaptureSettings, capture_steps
from lumitree.core.intrinsics import intrinsics_from_blender
from lumitree.core.rings import RingSettings

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", ".."))


def run(scene, out, settings):
    for _ in capture_steps(scene, str(out), settings):
        pass
    with open(os.path.join(out, "transforms.json")) as f:
        return json.load(f)


def test_plane_at_known_distance_gives_exactly_that_depth(empty_scene, tmp_path):
    # A camera straight above (the pole of the ring) looks at a horizontal plane 3 m below it.
    # Planar depth is 3 at every pixel; a radial distance would grow towards the corners.
    bpy.ops.mesh.primitive_plane_add(size=40.0, location=(0.0, 0.0, 0.0))
    settings = CaptureSettings(
        ring=RingSettings(rings=1, per_ring=1, elevation_min_deg=90.0, elevation_max_deg=90.0,
                          test_views=0),
        resolution=16, samples=1, radius_m=3.0, target=(0.0, 0.0, 0.0))
    doc = run(empty_scene, tmp_path / "ds", settings)
    c = channels(str(tmp_path / "ds" / doc["frames"][0]["file_path"]))
    assert np.all(c["Combined.A"] == 1.0)
    # float32 resolution of 3.0 is 2.4e-7
    assert np.max(np.abs(c["Depth.Z"] - 3.0)) <= 5e-7


def _random_unbundled_scene(seed):
    """Objects this repository does not ship: random primitives at random poses."""
    rng = random.Random(seed)
    adders = [bpy.ops.mesh.primitive_cube_add, bpy.ops.mesh.primitive_cone_add,
              bpy.ops.mesh.primitive_torus_add, bpy.ops.mesh.primitive_ico_sphere_add,
              bpy.ops.mesh.primitive_cylinder_add]
    for k in range(4):
        adders[rng.randrange(len(adders))](location=(rng.uniform(-2, 2), rng.uniform(-2, 2),
                                                     rng.uniform(0, 1.5)))
        obj = bpy.context.active_object
        obj.rotation_euler = (rng.uniform(0, 3), rng.uniform(0, 3), rng.uniform(0, 3))
        obj.scale = [rng.uniform(0.3, 1.2)] * 3
    bpy.ops.mesh.primitive_plane_add(size=30.0)
    light = bpy.data.objects.new("l", bpy.data.lights.new("l", "POINT"))
    light.location = (3, 3, 6)
    light.data.energy = 2000.0
    bpy.context.scene.collection.objects.link(light)


@pytest.mark.parametrize("source", ["glossy_spheres", "random"])
def test_unprojection_with_transforms_json_alone_lands_on_the_position_pass(
        empty_scene, tmp_path, source):
    if source == "random":
        _random_unbundled_scene(seed=7)
    else:
        for obj in list(bpy.data.objects):
            bpy.data.objects.remove(obj)
        runpy.run_path(os.path.join(ROOT, "example_scenes", f"{source}.py"))
    settings = CaptureSettings(ring=RingSettings(rings=2, per_ring=2, test_views=2),
                               resolution=48, samples=2)
    doc = run(bpy.context.scene, tmp_path / "ds", settings)
    lo = np.array(doc["lumitree"]["ring"]["subject_bounds"]["min"])
    hi = np.array(doc["lumitree"]["ring"]["subject_bounds"]["max"])
    scene_size = float(np.linalg.norm(hi - lo))
    assert [f["split"] for f in doc["frames"]].count("test") == 2
    background_seen = 0
    for frame in doc["frames"]:
        c = channels(str(tmp_path / "ds" / frame["file_path"]))
        depth, alpha = c["Depth.Z"], c["Combined.A"]
        sentinel = doc["lumitree"]["depth"]["background_sentinel"]
        surface = (alpha >= doc["lumitree"]["alpha_threshold"]) & (depth < sentinel)
        assert surface.sum() > 0.05 * surface.size
        # Background pixels are masked: no alpha and the sentinel depth.
        background = ~surface
        assert np.all(depth[alpha == 0.0] >= sentinel)
        assert np.all(alpha[depth >= sentinel] < doc["lumitree"]["alpha_threshold"])
        points = unproject(doc, frame, depth.astype(np.float64))
        truth = np.stack([c["Position.X"], c["Position.Y"], c["Position.Z"]], axis=-1)
        err = np.linalg.norm(points - truth, axis=-1)[surface]
        # The tolerance the issue sets; measured here: below 3e-6 of the scene size.
        assert err.max() <= 1e-4 * scene_size, (frame["file_path"], err.max() / scene_size)
        if frame["split"] == "test":
            assert "GlossDir.R" in c and "GlossInd.R" in c
        else:
            assert "GlossDir.R" not in c
        background_seen += int(background.sum())
    assert background_seen > 0  # some view sees past the scene: the mask had work to do


def test_shifted_vertical_fit_camera_intrinsics_match_blender(empty_scene, tmp_path):
    """The intrinsics formula (shift, sensor fit, non-square image) against Cycles itself."""
    bpy.ops.mesh.primitive_ico_sphere_add(subdivisions=3, radius=1.0)
    bpy.ops.mesh.primitive_plane_add(size=20.0, location=(0, 0, -1))
    cam_data = bpy.data.cameras.new("c")
    cam_data.lens, cam_data.sensor_width, cam_data.sensor_height = 30.0, 36.0, 20.0
    cam_data.sensor_fit, cam_data.shift_x, cam_data.shift_y = "VERTICAL", 0.12, -0.07
    cam = bpy.data.objects.new("c", cam_data)
    empty_scene.collection.objects.link(cam)
    empty_scene.camera = cam
    cam.location = (4.0, -5.0, 3.0)
    cam.rotation_euler = (math.radians(65), 0.0, math.radians(38))
    s = empty_scene
    s.render.engine = "CYCLES"
    s.cycles.samples, s.cycles.filter_width, s.cycles.use_denoising = 1, 0.01, False
    s.render.resolution_x, s.render.resolution_y = 40, 30
    s.render.image_settings.file_format = "OPEN_EXR_MULTILAYER"
    s.render.image_settings.color_depth = "32"
    s.view_layers[0].use_pass_z = s.view_layers[0].use_pass_position = True
    s.render.filepath = str(tmp_path / "v.exr")
    bpy.ops.render.render(write_still=True)
    bpy.context.view_layer.update()
    k = intrinsics_from_blender(30.0, 36.0, 20.0, "VERTICAL", 40, 30, 0.12, -0.07)
    doc = {"fl_x": k.fl_x, "fl_y": k.fl_y, "cx": k.cx, "cy": k.cy}
    frame = {"transform_matrix": [list(r) for r in cam.matrix_world]}
    c = channels(s.render.filepath)
    mask = c["Depth.Z"] < 1e9
    points = unproject(doc, frame, c["Depth.Z"].astype(np.float64))
    truth = np.stack([c["Position.X"], c["Position.Y"], c["Position.Z"]], axis=-1)
    assert mask.sum() > 0.5 * mask.size
    assert np.linalg.norm(points - truth, axis=-1)[mask].max() < 1e-4 * 10.0


def test_failed_capture_leaves_no_dataset(empty_scene, tmp_path):
    bpy.ops.mesh.primitive_cube_add()
    out = tmp_path / "ds"
    steps = capture_steps(empty_scene, str(out),
                          CaptureSettings(ring=RingSettings(rings=1, per_ring=3, test_views=0),
                                          resolution=8, samples=1))
    next(steps)  # one view rendered, then the user cancels
    steps.close()
    assert not out.exists()
    assert os.listdir(tmp_path) == []
    assert "lumitree_capture_camera" not in bpy.data.objects


def test_bad_settings_raise_capture_error(empty_scene, tmp_path):
    with pytest.raises(CaptureError, match="empty"):
        list(capture_steps(empty_scene, str(tmp_path / "a"), CaptureSettings()))
    bpy.ops.mesh.primitive_cube_add()
    with pytest.raises(CaptureError, match="resolution"):
        list(capture_steps(empty_scene, str(tmp_path / "b"), CaptureSettings(resolution=0)))
    with pytest.raises(CaptureError, match="unknown effect"):
        list(capture_steps(empty_scene, str(tmp_path / "c"), CaptureSettings(effects=["x"])))
    assert os.listdir(tmp_path) == []


def test_scene_settings_are_restored(empty_scene, tmp_path):
    bpy.ops.mesh.primitive_cube_add()
    empty_scene.render.resolution_x = 123
    empty_scene.render.engine = "BLENDER_WORKBENCH"  # exists under this name in 3.x and 4.x
    run(empty_scene, tmp_path / "ds",
        CaptureSettings(ring=RingSettings(rings=1, per_ring=1, test_views=1), resolution=8,
                        samples=1))
    assert empty_scene.render.resolution_x == 123
    assert empty_scene.render.engine == "BLENDER_WORKBENCH"


def test_sensor_8bit_writes_clipped_quantised_colour(empty_scene, tmp_path):
    # A bright light: the sphere's highlight saturates; with the 8-bit sensor it clips at 1.
    bpy.ops.mesh.primitive_uv_sphere_add(radius=1.0)
    light = bpy.data.objects.new("l", bpy.data.lights.new("l", "POINT"))
    light.location = (2, -2, 3)
    light.data.energy = 5000.0
    empty_scene.collection.objects.link(light)
    settings = CaptureSettings(ring=RingSettings(rings=1, per_ring=1, test_views=0),
                               resolution=16, samples=4, effects=["sensor_8bit"])
    doc = run(empty_scene, tmp_path / "ds", settings)
    assert "sensor_8bit" in doc["lumitree"]["effects"]["simulated"]
    c = channels(str(tmp_path / "ds" / doc["frames"][0]["file_path"]))
    rgb = np.stack([c["Combined.R"], c["Combined.G"], c["Combined.B"]], -1).astype(np.float64)
    assert rgb.max() == pytest.approx(1.0)  # saturated, clipped
    enc = np.where(rgb <= 0.0031308, 12.92 * rgb, 1.055 * np.power(rgb, 1 / 2.4) - 0.055)
    assert np.allclose(enc * 255, np.round(enc * 255), atol=1e-4)
    assert "Depth.Z" in c and np.all(np.isfinite(c["Depth.Z"]))


def _light(scene, name, kind, location, **props):
    data = bpy.data.lights.new(name, type=kind)
    for key, value in props.items():
        setattr(data, key, value)
    obj = bpy.data.objects.new(name, data)
    obj.location = location
    scene.collection.objects.link(obj)
    return obj


def test_truth_records_each_lights_type_and_size_and_textured_colours(empty_scene):
    """The truth block holds what the estimate is measured against: spot cones, area shapes,
    sizes (object scale included) and the way of their first side, the sun's angular diameter;
    and a textured base colour as textured, not as its unlinked socket's 0.8 grey."""
    from lumitree.capture import scene_truth
    _light(empty_scene, "spot", "SPOT", (0, 0, 3), spot_size=0.8, spot_blend=0.2,
           shadow_soft_size=0.05)
    area = _light(empty_scene, "area", "AREA", (2, 0, 3), shape="RECTANGLE", size=0.5,
                  size_y=0.25)
    area.scale = (2.0, 1.0, 1.0)
    area.rotation_euler = (0.0, 0.0, math.radians(30.0))  # turned in its plane
    _light(empty_scene, "sun", "SUN", (0, 0, 10), angle=math.radians(0.53))
    bpy.ops.mesh.primitive_plane_add()
    plane = bpy.context.active_object
    mat = bpy.data.materials.new("textured")
    mat.use_nodes = True
    tree = mat.node_tree
    bsdf = tree.nodes["Principled BSDF"]
    tree.links.new(tree.nodes.new("ShaderNodeTexChecker").outputs["Color"],
                   bsdf.inputs["Base Color"])
    plane.data.materials.append(mat)
    bpy.context.view_layer.update()
    truth = scene_truth(empty_scene)
    lights = {entry["name"]: entry for entry in truth["lights"]}
    assert lights["spot"]["type"] == "SPOT" and lights["spot"]["radius_m"] == pytest.approx(0.05)
    assert lights["spot"]["spot_angle_rad"] == pytest.approx(0.8)
    assert lights["spot"]["spot_blend"] == pytest.approx(0.2)
    assert lights["area"]["shape"] == "RECTANGLE"
    assert lights["area"]["size_m"] == pytest.approx([1.0, 0.25])
    turn = math.radians(30.0)
    assert lights["area"]["x_axis"] == pytest.approx([math.cos(turn), math.sin(turn), 0.0],
                                                     abs=1e-6)
    assert lights["sun"]["angular_diameter_rad"] == pytest.approx(math.radians(0.53))
    for name in ("spot", "area", "sun"):
        assert lights[name]["direction"] == pytest.approx([0.0, 0.0, -1.0], abs=1e-6)
    material = truth["materials"]["textured"]
    assert material["base_color"] is None and material["base_color_textured"] is True
    json.dumps(truth)  # it goes into transforms.json as it is
