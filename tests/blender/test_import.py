"""lumitree.import_model: the points and their attributes, the live material, bad input."""
import os

import bpy
import numpy as np
import pytest
from mathutils import Vector

import plyfile
from conftest import datablock_counts
from lumitree import nodes


def _synthetic(path, n=500, slots=2, seed=3):
    rng = np.random.default_rng(seed)
    pos = rng.uniform(-1, 1, (n, 3)).astype(np.float32)
    bg = rng.uniform(0, 1, (n, 3)).astype(np.float32)
    floats = {"lobe_count": rng.integers(0, slots + 1, n).astype(np.float32)}
    for k in range(slots):
        d = rng.normal(size=(n, 3))
        d /= np.linalg.norm(d, axis=1, keepdims=True)
        for i, a in enumerate("xyz"):
            floats[f"lobe{k}_dir_{a}"] = d[:, i].astype(np.float32)
        for c in "rgb":
            floats[f"lobe{k}_{c}"] = rng.uniform(0, 2, n).astype(np.float32)
        floats[f"lobe{k}_exponent"] = np.exp(rng.uniform(0, np.log(1e4), n)).astype(np.float32)
    return plyfile.write(path, pos, bg, floats)


def _read_attr(mesh, name, n, key="value", width=1):
    out = np.empty(n * width, dtype=np.float32)
    mesh.attributes[name].data.foreach_get(key, out)
    return out.reshape(n, width) if width > 1 else out


def test_import_creates_exactly_the_files_points_and_values(addon, tmp_path):
    path = str(tmp_path / "syn.ply")
    table = _synthetic(path)
    assert bpy.ops.lumitree.import_model(filepath=path) == {"FINISHED"}
    obj = bpy.data.objects["syn"]
    mesh = obj.data
    n = len(table)
    assert len(mesh.vertices) == n
    co = np.empty(3 * n, dtype=np.float32)
    mesh.vertices.foreach_get("co", co)
    np.testing.assert_array_equal(co.reshape(n, 3)[:, 0], table["x"])
    np.testing.assert_array_equal(co.reshape(n, 3)[:, 2], table["z"])
    for name in table.dtype.names:
        if name in ("x", "y", "z", "red", "green", "blue"):
            continue
        np.testing.assert_array_equal(_read_attr(mesh, name, n), table[name], err_msg=name)
    centre = _read_attr(mesh, "centre", n, "vector", 3)
    np.testing.assert_array_equal(centre[:, 1], table["y"])
    assert obj.name in bpy.data.collections["lumitree"].objects
    assert obj["lumitree_method"] == "phong"
    assert obj.modifiers["lumitree display"].node_group is not None
    assert mesh.materials[0].node_tree.nodes.get("Emission") is not None


def _render_setup(scene, w, h, samples=1):
    scene.render.engine = "CYCLES"
    scene.cycles.samples = samples
    scene.cycles.use_denoising = False
    scene.cycles.filter_width = 0.01
    scene.render.film_transparent = True
    scene.render.resolution_x, scene.render.resolution_y = w, h
    scene.render.resolution_percentage = 100
    scene.view_settings.view_transform = "Standard"
    scene.view_settings.look = "None"
    scene.world = bpy.data.worlds.new("black")
    scene.world.color = (0.0, 0.0, 0.0)
    scene.render.image_settings.file_format = "OPEN_EXR"
    scene.render.image_settings.color_depth = "32"


def _render(scene, path):
    from lumitree.core import exr_image
    scene.render.filepath = path
    bpy.ops.render.render(write_still=True)
    return exr_image.rgba(path)


ROW = np.array([[-0.5, 0, 0], [0, 0, 0], [0.5, 0, 0]], np.float32)  # three points, seen from +Z
ROW_CAMERA = np.array([0.0, 0.0, 5.0])


def _render_row(tmp_path, floats, display, name="row"):
    """Imports the three ROW points (background 0.1) with `floats` and renders them from
    ROW_CAMERA; returns each point's pixel at its centre."""
    from mathutils import Vector
    bg = np.full((3, 3), 0.1, np.float32)
    path = str(tmp_path / f"{name}.ply")
    plyfile.write(path, ROW, bg, floats, voxel_m=0.2)
    assert bpy.ops.lumitree.import_model(filepath=path, display=display) == {"FINISHED"}
    scene = bpy.context.scene
    cam_obj = bpy.data.objects.new("cam", bpy.data.cameras.new("cam"))
    scene.collection.objects.link(cam_obj)
    cam_obj.location = Vector(ROW_CAMERA)
    scene.camera = cam_obj
    _render_setup(scene, 64, 16)
    img = _render(scene, str(tmp_path / f"{name}.exr"))
    focal_px = cam_obj.data.lens / cam_obj.data.sensor_width * 64
    out = []
    for k, x in enumerate(ROW[:, 0]):
        col = int(32 + x / 5.0 * focal_px)  # the column of the point's centre
        assert img[8, col, 3] > 0.99, f"point {k} not drawn at column {col}"
        out.append(img[8, col, :3])
    return np.array(out)


def _one_lobe(dirs, rgb, expo, flat_top=None):
    floats = {"lobe_count": np.ones(3, np.float32)}
    for i, a in enumerate("xyz"):
        floats[f"lobe0_dir_{a}"] = dirs[:, i].astype(np.float32)
    for c in "rgb":
        floats[f"lobe0_{c}"] = rgb
    floats["lobe0_exponent"] = expo
    if flat_top is not None:
        floats["lobe0_flat_top"] = flat_top
    return floats


def _row_to_camera():
    return (ROW_CAMERA - ROW) / np.linalg.norm(ROW_CAMERA - ROW, axis=1, keepdims=True)


@pytest.mark.parametrize("display", [nodes.DISPLAY_POINTS, nodes.DISPLAY_ICOSPHERES])
def test_live_material_evaluates_background_plus_lobes_exactly(addon, tmp_path, display):
    """Three points in a row seen from +Z: a lobe aimed at the camera (n = 1), a very sharp lobe
    aimed at the camera (n = 1000: the direction must be the centre's, not the shaded spot's) and
    one aimed away. Each point's pixels must show exactly bg + rgb * max(cos, 0)^n."""
    to_cam = _row_to_camera()
    tilt = np.array([np.sin(0.3), 0, np.cos(0.3)])  # 0.3 rad off the first point's view
    dirs = np.stack([tilt, to_cam[1], [0, 0, -1]])
    rgb = np.array([0.5, 0.3, 0.9], np.float32)
    expo = np.array([3.0, 1000.0, 5.0], np.float32)
    got = _render_row(tmp_path, _one_lobe(dirs, rgb, expo), display)
    expect = 0.1 + rgb * np.maximum((dirs * to_cam).sum(axis=1), 0) ** expo
    assert 0.2 < expect[0] < 0.59 and expect[1] > 0.39 and abs(expect[2] - 0.1) < 1e-6
    tree = bpy.data.objects["row"].data.materials[0].node_tree
    assert "ARCCOSINE" not in {n.operation for n in tree.nodes if n.bl_idname == "ShaderNodeMath"}
    for k in range(3):
        # Emission through the Standard view is exact to float rounding (measured: at most 8e-8).
        assert got[k, 0] == pytest.approx(expect[k], abs=1e-4), f"point {k}"


def test_live_material_shows_a_flat_top(addon, tmp_path):
    """A global model's lobe from a light with a size is flat over its disc: 0.1 rad off the
    peak with a flat top of 0.15 rad, the full colour; 0.3 rad off, cos(0.15)^n; and a lobe with
    no flat top (0) in the same material is the plain bell."""
    to_cam = _row_to_camera()
    dirs = []
    for v, angle in zip(to_cam, (0.1, 0.3, 0.3)):
        side = np.cross(v, [0.0, 1.0, 0.0])
        side /= np.linalg.norm(side)
        dirs.append(np.cos(angle) * v + np.sin(angle) * side)
    dirs = np.array(dirs)
    rgb = np.array([0.5, 0.3, 0.9], np.float32)
    expo = np.array([200.0, 50.0, 5.0], np.float32)
    flat = np.array([0.15, 0.15, 0.0], np.float32)
    got = _render_row(tmp_path, _one_lobe(dirs, rgb, expo, flat), nodes.DISPLAY_POINTS, "flat")
    expect = 0.1 + rgb * np.array([1.0, np.cos(0.15) ** 50, np.cos(0.3) ** 5])  # rgb: per point
    for k in range(3):
        # float acos and cos in the shader: measured within 1e-6 of the float64 value.
        assert got[k, 0] == pytest.approx(expect[k], abs=1e-4), f"point {k}"
    tree = bpy.data.objects["flat"].data.materials[0].node_tree
    attributes = {n.attribute_name for n in tree.nodes if n.bl_idname == "ShaderNodeAttribute"}
    assert nodes.PACKED_FLAT_TOPS in attributes
    assert "ARCCOSINE" in {n.operation for n in tree.nodes if n.bl_idname == "ShaderNodeMath"}


def _many_lobes(slots, rng):
    """`slots` lobes on each ROW point, near its view (so that each one shows), with flat tops."""
    to_cam = _row_to_camera()
    floats = {"lobe_count": np.full(3, slots, np.float32)}
    params = []
    for k in range(slots):
        dirs = to_cam + rng.normal(0.0, 0.25, (3, 3))
        dirs /= np.linalg.norm(dirs, axis=1, keepdims=True)
        rgb = rng.uniform(0.02, 0.12, 3).astype(np.float32)
        expo = rng.uniform(2.0, 40.0, 3).astype(np.float32)
        flat = rng.uniform(0.0, 0.1, 3).astype(np.float32)
        for i, a in enumerate("xyz"):
            floats[f"lobe{k}_dir_{a}"] = dirs[:, i].astype(np.float32)
        for c, value in zip("rgb", rgb):
            floats[f"lobe{k}_{c}"] = np.full(3, value, np.float32)
        floats[f"lobe{k}_exponent"] = expo
        floats[f"lobe{k}_flat_top"] = flat
        params.append((dirs.astype(np.float32), rgb, expo, flat))
    return floats, params


def _expected(params, slots):
    to_cam = _row_to_camera()
    total = np.full((3, 3), 0.1)
    for dirs, rgb, expo, flat in params[:slots]:
        theta = np.arccos(np.clip((dirs * to_cam).sum(axis=1), -1.0, 1.0))
        total += rgb[None, :] * (np.cos(np.maximum(theta - flat, 0.0)) ** expo)[:, None]
    return total


def test_live_material_sums_as_many_lobes_as_eevee_allows(addon, tmp_path):
    """Five lobes with flat tops on every point, the most one material can read within Eevee's
    16 attributes: each point shows bg + the sum of all five."""
    slots = nodes.max_material_slots(flat_tops=True)
    assert slots == 5 and nodes.material_attributes(slots, True) == 16
    floats, params = _many_lobes(slots, np.random.default_rng(7))
    got = _render_row(tmp_path, floats, nodes.DISPLAY_POINTS, "five")
    obj = bpy.data.objects["five"]
    assert obj["lumitree_points_with_lobes_not_shown"] == 0
    tree = obj.data.materials[0].node_tree
    names = {n.attribute_name for n in tree.nodes if n.bl_idname == "ShaderNodeAttribute"}
    assert len(names) == 16 and {"lt_exponents1", "lt_flat_tops1", "lt_lobe4_dir"} <= names
    # float acos, cos and pow in the shader: within 1e-4 of float64, as for one lobe.
    np.testing.assert_allclose(got, _expected(params, slots), atol=1e-4)


def test_lobes_past_the_material_limit_stay_attributes_and_are_reported(addon, tmp_path):
    floats, params = _many_lobes(7, np.random.default_rng(8))
    got = _render_row(tmp_path, floats, nodes.DISPLAY_POINTS, "seven")
    obj = bpy.data.objects["seven"]
    assert obj["lumitree_lobe_slots_shown"] == 5
    assert obj["lumitree_points_with_lobes_not_shown"] == 3
    assert "lobe6_exponent" in obj.data.attributes and "lt_lobe6_dir" in obj.data.attributes
    np.testing.assert_allclose(got, _expected(params, 5), atol=1e-4)


def _bad_input_leaves_nothing(path, match):
    before = datablock_counts()
    with pytest.raises(RuntimeError, match=match):
        bpy.ops.lumitree.import_model(filepath=path)
    assert datablock_counts() == before


def test_missing_file_is_reported_and_nothing_is_imported(addon, tmp_path):
    _bad_input_leaves_nothing(str(tmp_path / "absent.ply"), "cannot open")


def test_a_file_that_is_not_a_ply_is_reported(addon, tmp_path):
    path = tmp_path / "notes.ply"
    path.write_text("these are not points\n")
    _bad_input_leaves_nothing(str(path), "not a PLY")


def test_a_ply_that_is_not_lumitrees_is_reported(addon, tmp_path):
    path = tmp_path / "mesh.ply"
    path.write_bytes(b"ply\nformat binary_little_endian 1.0\nelement vertex 1\n"
                     b"property float x\nproperty float y\nproperty float z\n"
                     b"property float nx\nend_header\n" + bytes(16))
    _bad_input_leaves_nothing(str(path), "not a lumitree export")


def test_a_truncated_ply_is_reported(addon, tmp_path):
    path = str(tmp_path / "cut.ply")
    _synthetic(path, n=100)
    with open(path, "r+b") as f:
        f.truncate(os.path.getsize(path) - 10)
    _bad_input_leaves_nothing(path, "truncated")


def test_a_failure_after_the_lumitree_collection_was_made_removes_it(addon, tmp_path, monkeypatch):
    from lumitree import importer
    path = str(tmp_path / "syn.ply")
    _synthetic(path, n=20)

    def broken(*args, **kwargs):
        raise RuntimeError("injected failure while building the material")
    monkeypatch.setattr(importer.nodes, "build_live_material", broken)
    before = datablock_counts()
    with pytest.raises(RuntimeError, match="injected"):
        importer.import_model(bpy.context, path)
    assert datablock_counts() == before


def test_a_global_model_imports_its_normals_materials_and_predicted_lobes(addon, fixtures):
    from lumitree.core.ply import read_lumitree_ply
    path = os.path.join(fixtures, "global.ply")
    ply = read_lumitree_ply(path)
    assert bpy.ops.lumitree.import_model(filepath=path) == {"FINISHED"}
    mesh = bpy.data.objects["global"].data
    n = ply.count
    for name in ("normal_x", "normal_y", "normal_z", "material", "lobe0_exponent"):
        np.testing.assert_array_equal(_read_attr(mesh, name, n), ply.columns[name], err_msg=name)
    normals = np.stack([ply.columns[f"normal_{a}"] for a in "xyz"], axis=1)
    np.testing.assert_allclose(np.linalg.norm(normals, axis=1), 1.0, atol=1e-4)
    # The global lobes are in the lobe slots, so the live material shows them.
    assert (ply.columns["lobe_count"] > 0).sum() > 100
    assert ply.columns["material"].max() >= 1


def test_the_estimated_lights_import_as_markers_beside_the_points(addon, fixtures):
    from lumitree.core.ply import read_lumitree_ply
    path = os.path.join(fixtures, "global.ply")
    (light,) = read_lumitree_ply(path).lights()
    assert bpy.ops.lumitree.import_model(filepath=path) == {"FINISHED"}
    points = bpy.data.objects["global"]
    marker = bpy.data.objects["global light 0"]
    assert marker.type == "LIGHT" and marker.data.type == "POINT" and marker.parent == points
    np.testing.assert_allclose(marker.matrix_world.translation, light.position, atol=1e-5)
    assert marker.data.shadow_soft_size == pytest.approx(light.size)
    # Markers only: they add no light to the scene's own renders.
    assert marker.data.energy == 0.0 and marker.hide_render
    assert marker.name in bpy.data.collections["lumitree"].objects


def test_an_estimated_sun_shines_along_its_direction(addon, tmp_path):
    path = str(tmp_path / "sun.ply")
    table = _synthetic(path)
    towards = np.array([0.0, 0.6, 0.8])
    plyfile.write(path, np.stack([table[a] for a in "xyz"], axis=1),
                  np.stack([table[f"bg_{c}"] for c in "rgb"], axis=1),
                  comments=["lumitree light directional 0 0.6 0.8 0.0047"])
    assert bpy.ops.lumitree.import_model(filepath=path) == {"FINISHED"}
    sun = bpy.data.objects["sun light 0"]
    assert sun.data.type == "SUN" and sun.data.angle == pytest.approx(2 * 0.0047)
    shines = np.array(sun.matrix_world.to_3x3() @ Vector((0.0, 0.0, -1.0)))
    np.testing.assert_allclose(shines, -towards, atol=1e-6)


def test_an_estimated_area_light_is_a_disc_shining_along_its_normal(addon, tmp_path):
    path = str(tmp_path / "area.ply")
    table = _synthetic(path)
    normal = np.array([0.0, 0.6, -0.8])
    plyfile.write(path, np.stack([table[a] for a in "xyz"], axis=1),
                  np.stack([table[f"bg_{c}"] for c in "rgb"], axis=1),
                  comments=["lumitree light area -2 -2.5 2.8 0 0.6 -0.8 0.4"])
    assert bpy.ops.lumitree.import_model(filepath=path) == {"FINISHED"}
    area = bpy.data.objects["area light 0"]
    assert area.data.type == "AREA" and area.data.shape == "DISK"
    assert area.data.size == pytest.approx(0.8)
    assert area.data.energy == 0.0 and area.hide_render
    np.testing.assert_allclose(area.matrix_world.translation, (-2.0, -2.5, 2.8), atol=1e-5)
    shines = np.array(area.matrix_world.to_3x3() @ Vector((0.0, 0.0, -1.0)))
    np.testing.assert_allclose(shines, normal, atol=1e-6)


def test_a_measured_rectangle_is_a_rectangle_with_its_long_side_along_local_x(addon, tmp_path):
    """The emitter the shadows measured is the marker's shape: Size the long side, Size Y the
    short one, turned as the capture's truth records a rectangle (size_m[0] along local X)."""
    path = str(tmp_path / "box.ply")
    table = _synthetic(path)
    normal = np.array([0.0, 0.6, -0.8])
    long_axis = np.array([1.0, 0.0, 0.0])
    plyfile.write(path, np.stack([table[a] for a in "xyz"], axis=1),
                  np.stack([table[f"bg_{c}"] for c in "rgb"], axis=1),
                  comments=["lumitree light area -2 -2.5 2.8 0 0.6 -0.8 0",
                            "lumitree penumbra 0.52 1.3 0.62 1 0 0"])
    assert bpy.ops.lumitree.import_model(filepath=path) == {"FINISHED"}
    box = bpy.data.objects["box light 0"]
    assert box.data.type == "AREA" and box.data.shape == "RECTANGLE"
    assert (box.data.size, box.data.size_y) == (pytest.approx(1.3), pytest.approx(0.62))
    assert box["lumitree_size"] == 0.0 and box["lumitree_penumbra_radius"] == pytest.approx(0.52)
    turn = box.matrix_world.to_3x3()
    np.testing.assert_allclose(np.array(turn @ Vector((0.0, 0.0, -1.0))), normal, atol=1e-6)
    np.testing.assert_allclose(np.array(turn @ Vector((1.0, 0.0, 0.0))), long_axis, atol=1e-6)


def test_an_estimated_spot_light_keeps_its_cone_and_shines_along_its_axis(addon, tmp_path):
    path = str(tmp_path / "spot.ply")
    table = _synthetic(path)
    axis = np.array([0.0, 0.6, -0.8])
    plyfile.write(path, np.stack([table[a] for a in "xyz"], axis=1),
                  np.stack([table[f"bg_{c}"] for c in "rgb"], axis=1),
                  comments=["lumitree light spot -1.8 -1.6 3.6 0 0.6 -0.8 0.05 0.87 0.15"])
    assert bpy.ops.lumitree.import_model(filepath=path) == {"FINISHED"}
    spot = bpy.data.objects["spot light 0"]
    assert spot.data.type == "SPOT" and spot.data.shadow_soft_size == pytest.approx(0.05)
    assert spot.data.spot_size == pytest.approx(0.87)
    assert spot.data.spot_blend == pytest.approx(0.15)
    assert spot.data.energy == 0.0 and spot.hide_render
    np.testing.assert_allclose(spot.matrix_world.translation, (-1.8, -1.6, 3.6), atol=1e-5)
    shines = np.array(spot.matrix_world.to_3x3() @ Vector((0.0, 0.0, -1.0)))
    np.testing.assert_allclose(shines, axis, atol=1e-6)


def test_a_three_light_model_shows_every_lobe_live(addon, fixtures):
    """A global model of three_lights (build_fixtures.py): points lit by all three lights carry a
    lobe each, all in the PLY, all in the material."""
    from lumitree.core.ply import read_lumitree_ply
    path = os.path.join(fixtures, "three_lights.ply")
    ply = read_lumitree_ply(path)
    slots = ply.lobe_slots()
    assert slots == int(ply.columns["lobe_count"].max()) and slots >= 3
    # Measured: 277 of the sphere's 2551 points (the matte floor has no lobes).
    assert (ply.columns["lobe_count"] >= 3).sum() > 100
    assert bpy.ops.lumitree.import_model(filepath=path) == {"FINISHED"}
    obj = bpy.data.objects["three_lights"]
    assert obj["lumitree_lobe_slots_shown"] == slots
    assert obj["lumitree_points_with_lobes_not_shown"] == 0
    tree = obj.data.materials[0].node_tree
    names = {n.attribute_name for n in tree.nodes if n.bl_idname == "ShaderNodeAttribute"}
    assert {f"lt_lobe{k}_dir" for k in range(slots)} <= names and len(names) <= 16
    n = ply.count
    for k in range(slots):
        np.testing.assert_array_equal(_read_attr(obj.data, f"lobe{k}_exponent", n),
                                      ply.columns[f"lobe{k}_exponent"])


def test_the_live_material_reads_few_enough_attributes_for_eevee(addon, fixtures):
    """Eevee compiles at most 16 attributes into a material (seen under Xvfb: with one float
    attribute per PLY column, a two-lobe model failed to compile). The material reads packed
    vectors instead."""
    bpy.ops.lumitree.import_model(filepath=os.path.join(fixtures, "global.ply"))
    mat = bpy.data.objects["global"].data.materials[0]
    names = {n.attribute_name for n in mat.node_tree.nodes if n.bl_idname == "ShaderNodeAttribute"}
    assert len(names) <= 16, sorted(names)
    from lumitree.core.ply import read_lumitree_ply
    ply = read_lumitree_ply(os.path.join(fixtures, "global.ply"))
    flat = any((ply.columns[c] > 0).any() for c in ply.columns if c.endswith("_flat_top"))
    # bg, centre, exponents, 2 x (direction, colour), and the flat tops where the light has a size.
    assert ply.lobe_slots() == 2 and len(names) == 7 + flat
    assert len(names) == nodes.material_attributes(2, flat)
