"""The bpy-free PLY reader: lumitree's layout in, one clear error for anything else."""
import os
import sys

import numpy as np
import pytest

sys.path.insert(0, os.path.join(os.path.dirname(__file__), "..", "blender"))
import plyfile  # noqa: E402
from lumitree.core.ply import PlyError, read_lumitree_ply  # noqa: E402


def _write(tmp_path, n=7, **kw):
    pos = np.arange(3 * n, dtype=np.float32).reshape(n, 3)
    floats = {"lobe_count": np.ones(n, np.float32)}
    for f in plyfile.LOBE_FIELDS:
        floats["lobe0_" + f] = np.linspace(1, 2, n).astype(np.float32)
    path = str(tmp_path / "m.ply")
    table = plyfile.write(path, pos, np.full((n, 3), 0.25, np.float32), floats, **kw)
    return path, table


def test_reads_every_column_and_the_comments(tmp_path):
    path, table = _write(tmp_path)
    ply = read_lumitree_ply(path)
    assert ply.count == 7 and ply.method == "phong" and ply.voxel_m == pytest.approx(0.05)
    assert ply.lobe_slots() == 1
    for name in table.dtype.names:
        np.testing.assert_array_equal(ply.columns[name], table[name])
    np.testing.assert_array_equal(ply.positions()[:, 1], table["y"])


def test_reads_the_estimated_lights(tmp_path):
    path, _ = _write(tmp_path, comments=["lumitree light point 2 -3 4 0.25",
                                         "lumitree light directional 0 0.6 0.8 0.0047",
                                         "lumitree light area -2 -2.5 2.8 0 0.6 -0.8 0.4",
                                         "lumitree light spot -1.8 -1.6 3.6 0 0.6 -0.8 0.05 0.87 "
                                         "0.15"])
    lights = read_lumitree_ply(path).lights()
    assert [(light.kind, light.position, light.size, light.normal) for light in lights] == [
        ("point", (2.0, -3.0, 4.0), 0.25, None), ("directional", (0.0, 0.6, 0.8), 0.0047, None),
        ("area", (-2.0, -2.5, 2.8), 0.4, (0.0, 0.6, -0.8)),
        ("spot", (-1.8, -1.6, 3.6), 0.05, (0.0, 0.6, -0.8))]
    assert (lights[3].spot_angle_rad, lights[3].spot_blend) == (0.87, 0.15)


@pytest.mark.parametrize("comment", ["lumitree light spot 0 0 1 0", "lumitree light point 0 0 1",
                                     "lumitree light spot 0 0 1 0 0 -1 0 0.8",
                                     "lumitree light spot 0 0 1 0 0 -1 0 0 0.2",
                                     "lumitree light spot 0 0 1 0 0 -1 0 0.8 1.5",
                                     "lumitree light spot 0 0 1 0 0 -2 0 0.8 0.2",
                                     "lumitree light spot 0 0 1 0 0 -1 -1 0.8 0.2",
                                     "lumitree light point 0 nan 1 0",
                                     "lumitree light point 0 0 1 -1",
                                     "lumitree light directional 0 0 2 0",
                                     "lumitree light area 0 0 1 0 0 -1",
                                     "lumitree light area 0 0 1 0 0 -2 0.3",
                                     "lumitree light area 0 0 1 0 0 -1 -0.3"])
def test_a_malformed_light_is_refused_naming_the_file_and_the_comment(tmp_path, comment):
    path, _ = _write(tmp_path, comments=[comment])
    with pytest.raises(PlyError) as e:
        read_lumitree_ply(path).lights()
    assert path in str(e.value) and comment in str(e.value)


def test_a_lights_penumbra_follows_its_own_comment(tmp_path):
    path, _ = _write(tmp_path, comments=["lumitree light area -2 -2.5 2.8 0 0.6 -0.8 0",
                                         "lumitree penumbra 0.52 1.3 0.62 1 0 0",
                                         "lumitree light point 2 -3 4 0",
                                         "lumitree light spot -1.8 -1.6 3.6 0 0.6 -0.8 0 0.87 0.15",
                                         "lumitree penumbra 0.1"])
    area, point, spot = read_lumitree_ply(path).lights()
    assert (area.penumbra_radius, area.penumbra_rectangle) == (0.52, (1.3, 0.62, (1.0, 0.0, 0.0)))
    assert (point.penumbra_radius, point.penumbra_rectangle) == (0.0, None)
    assert (spot.penumbra_radius, spot.penumbra_rectangle) == (0.1, None)


@pytest.mark.parametrize("comments", [
    ["lumitree penumbra 0.5"],                                                # no light before
    ["lumitree light directional 0 0.6 0.8 0", "lumitree penumbra 0.5"],     # a sun's
    ["lumitree light point 2 -3 4 0", "lumitree penumbra 0.5 1.3 0.6 1 0 0"],  # a point's sides
    ["lumitree light area 0 0 1 0 0 -1 0", "lumitree penumbra 0"],
    ["lumitree light area 0 0 1 0 0 -1 0", "lumitree penumbra 0.5 1.3"],
    ["lumitree light area 0 0 1 0 0 -1 0", "lumitree penumbra 0.5 0.6 1.3 1 0 0"],
    ["lumitree light area 0 0 1 0 0 -1 0", "lumitree penumbra 0.5 1.3 0.6 2 0 0"],
    ["lumitree light area 0 0 1 0 0 -1 0", "lumitree penumbra nan"]])
def test_a_malformed_penumbra_is_refused_naming_the_file_and_the_comment(tmp_path, comments):
    path, _ = _write(tmp_path, comments=comments)
    with pytest.raises(PlyError) as e:
        read_lumitree_ply(path).lights()
    assert path in str(e.value) and comments[-1] in str(e.value)


def test_the_native_exporter_file_reads(tmp_path):
    fixtures = os.path.join(os.path.dirname(__file__), "..", "..", "build", "test-fixtures",
                            "blender", "model.ply")
    if not os.path.isfile(fixtures):
        pytest.fail(f"{fixtures}: missing; tools/test builds it before this suite")
    ply = read_lumitree_ply(fixtures)
    assert ply.count > 1000 and ply.lobe_slots() == 2 and ply.method == "phong"


@pytest.mark.parametrize("body, match", [
    (b"", "no 'ply' magic"),
    (b"ply\nformat ascii 1.0\nelement vertex 0\nend_header\n", "binary_little_endian"),
    (b"ply\nformat binary_little_endian 1.0\nelement vertex 1\nproperty float x\nend_header\n",
     "not a lumitree export"),
    (b"ply\nformat binary_little_endian 1.0\nelement vertex 1\n", "end_header"),
    (b"ply\nformat binary_little_endian 1.0\nelement face 1\nend_header\n", "element vertex"),
])
def test_foreign_files_are_refused_with_the_reason(tmp_path, body, match):
    path = tmp_path / "bad.ply"
    path.write_bytes(body)
    with pytest.raises(PlyError, match=match) as e:
        read_lumitree_ply(str(path))
    assert str(path) in str(e.value)


def test_truncated_and_overlong_bodies_are_refused(tmp_path):
    path, _ = _write(tmp_path, truncate_bytes=5)
    with pytest.raises(PlyError, match="truncated"):
        read_lumitree_ply(path)
    path, _ = _write(tmp_path)
    with open(path, "ab") as f:
        f.write(b"\0")
    with pytest.raises(PlyError, match="after the last vertex"):
        read_lumitree_ply(path)


def test_nan_values_are_refused(tmp_path):
    path, table = _write(tmp_path)
    data = bytearray(open(path, "rb").read())
    at = data.index(b"end_header\n") + len(b"end_header\n") + table.dtype.fields["bg_g"][1]
    data[at:at + 4] = np.float32(np.nan).tobytes()
    open(path, "wb").write(bytes(data))
    with pytest.raises(PlyError, match="'bg_g' has a NaN"):
        read_lumitree_ply(path)
