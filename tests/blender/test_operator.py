import json
import os

import bpy
import pytest

import lumitree


@pytest.fixture
def addon(empty_scene):
    lumitree.register()
    yield empty_scene
    lumitree.unregister()


def test_render_ring_operator_writes_a_dataset(addon, tmp_path):
    bpy.ops.mesh.primitive_monkey_add()
    p = addon.lumitree_capture
    p.output_dir = str(tmp_path / "ds")
    p.rings, p.per_ring, p.test_views, p.resolution, p.samples = 1, 2, 1, 8, 1
    p.effects = "shadows"
    assert bpy.ops.lumitree.render_ring() == {"FINISHED"}
    doc = json.loads((tmp_path / "ds" / "transforms.json").read_text())
    assert len(doc["frames"]) == 3
    assert doc["lumitree"]["effects"]["simulated"] == ["direct_highlights", "shadows"]


def test_render_ring_operator_reports_errors_instead_of_raising(addon, tmp_path):
    blocker = tmp_path / "file"
    blocker.write_text("x")
    p = addon.lumitree_capture
    p.output_dir = str(blocker / "ds")
    # Empty scene: the operator reports and cancels; no exception reaches the caller.
    with pytest.raises(RuntimeError, match="empty"):
        bpy.ops.lumitree.render_ring()  # bpy turns an ERROR report into RuntimeError in scripts
    bpy.ops.mesh.primitive_cube_add()
    with pytest.raises(RuntimeError, match="cannot write"):
        bpy.ops.lumitree.render_ring()
    assert os.listdir(tmp_path) == ["file"]
