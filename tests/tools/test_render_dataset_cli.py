"""tools/render-dataset from the outside: bad input gives one line and a non-zero exit, and
never leaves a dataset (or a half-written one) behind."""
import json
import os
import subprocess

import pytest

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", ".."))
TOOL = os.path.join(ROOT, "tools", "render-dataset")
TINY = ["--rings", "1", "--per-ring", "2", "--test-views", "1", "--resolution", "8",
        "--samples", "1"]


def run(*args):
    return subprocess.run([TOOL, *args], capture_output=True, text=True, timeout=300)


def error_lines(proc):
    return [line for line in proc.stderr.splitlines() if line.strip()]


def assert_one_line_failure(proc, needle):
    assert proc.returncode != 0
    lines = error_lines(proc)
    assert len(lines) == 1, proc.stderr
    assert lines[0].startswith("render-dataset: error:") and needle in lines[0], lines[0]
    assert "Traceback" not in proc.stdout + proc.stderr


def leftovers(folder):
    return [n for n in os.listdir(folder) if "partial" in n or n == "ds"]


def test_missing_scene_file(tmp_path):
    proc = run(str(tmp_path / "nope.py"), "-o", str(tmp_path / "ds"), *TINY)
    assert_one_line_failure(proc, "nope.py")
    assert leftovers(tmp_path) == []


def test_missing_blend_file(tmp_path):
    proc = run(str(tmp_path / "nope.blend"), "-o", str(tmp_path / "ds"), *TINY)
    assert_one_line_failure(proc, "nope.blend")


def test_empty_scene(tmp_path):
    script = tmp_path / "empty.py"
    script.write_text("EFFECTS = []\n")
    proc = run(str(script), "-o", str(tmp_path / "ds"), *TINY)
    assert_one_line_failure(proc, "empty")
    assert leftovers(tmp_path) == []


def test_zero_resolution(tmp_path):
    scene = os.path.join(ROOT, "example_scenes", "diffuse_only.py")
    proc = run(scene, "-o", str(tmp_path / "ds"), *TINY, "--resolution", "0")
    assert_one_line_failure(proc, "resolution")
    assert leftovers(tmp_path) == []


@pytest.mark.parametrize("where", ["under_a_file", "read_only_fs"])
def test_unwritable_output(tmp_path, where):
    # Tests may run as root, for whom permission bits do not apply: use places nobody can write.
    if where == "under_a_file":
        blocker = tmp_path / "file"
        blocker.write_text("x")
        out = blocker / "ds"
    else:
        out = "/proc/lumitree-test-ds"
    scene = os.path.join(ROOT, "example_scenes", "diffuse_only.py")
    proc = run(scene, "-o", str(out), *TINY)
    assert_one_line_failure(proc, "cannot write")
    assert not os.path.exists(str(out))


def test_existing_dataset_is_not_overwritten_without_the_flag(tmp_path):
    out = tmp_path / "ds"
    out.mkdir()
    (out / "keep.txt").write_text("mine")
    scene = os.path.join(ROOT, "example_scenes", "diffuse_only.py")
    proc = run(scene, "-o", str(out), *TINY)
    assert_one_line_failure(proc, "--overwrite")
    assert (out / "keep.txt").read_text() == "mine"


def test_scene_script_error_is_one_line(tmp_path):
    script = tmp_path / "broken.py"
    script.write_text("import bpy\nraise RuntimeError('no such thing')\n")
    proc = run(str(script), "-o", str(tmp_path / "ds"), *TINY)
    assert_one_line_failure(proc, "no such thing")


def test_declared_effects_are_recorded_and_flag_overrides(tmp_path):
    scene = os.path.join(ROOT, "example_scenes", "diffuse_only.py")
    proc = run(scene, "-o", str(tmp_path / "ds"), *TINY)
    assert proc.returncode == 0, proc.stderr
    doc = json.loads((tmp_path / "ds" / "transforms.json").read_text())
    assert doc["lumitree"]["effects"]["simulated"] == ["direct_highlights", "shadows"]
    assert doc["lumitree"]["effects"]["light_paths"]["glossy_bounces"] == 0
    assert sorted(os.listdir(tmp_path / "ds")) == ["test", "train", "transforms.json"]
    proc = run(scene, "-o", str(tmp_path / "ds2"), *TINY, "--effects", "glossy_interreflection")
    assert proc.returncode == 0, proc.stderr
    doc = json.loads((tmp_path / "ds2" / "transforms.json").read_text())
    assert doc["lumitree"]["effects"]["simulated"] == ["direct_highlights",
                                                       "glossy_interreflection"]
    assert doc["lumitree"]["effects"]["light_paths"]["glossy_bounces"] > 0


def test_blend_file_input(tmp_path):
    """A saved .blend works like a scene script; its declared effects come from the scene's
    `lumitree_effects` property."""
    blend = tmp_path / "scene.blend"
    script = os.path.join(ROOT, "example_scenes", "two_lights.py")
    expr = ("import bpy, runpy; [bpy.data.objects.remove(o) for o in list(bpy.data.objects)]; "
            f"runpy.run_path({script!r}); "
            "bpy.context.scene['lumitree_effects'] = 'shadows'; "
            f"bpy.ops.wm.save_as_mainfile(filepath={str(blend)!r})")
    subprocess.run(["blender", "-b", "--factory-startup", "--python-exit-code", "1",
                    "--python-expr", expr], check=True, capture_output=True, timeout=300)
    proc = run(str(blend), "-o", str(tmp_path / "ds"), *TINY)
    assert proc.returncode == 0, proc.stderr
    doc = json.loads((tmp_path / "ds" / "transforms.json").read_text())
    assert doc["lumitree"]["effects"]["simulated"] == ["direct_highlights", "shadows"]
    assert len(doc["lumitree"]["truth"]["lights"]) == 2
