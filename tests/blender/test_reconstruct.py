"""The Reconstruct operator: the real executable, a scripted stand-in, and a missing one."""
import os
import stat

import bpy
import pytest

from conftest import datablock_counts


def _panel(fixtures, tmp_path, method="diffuse"):
    p = bpy.context.scene.lumitree_compare
    p.dataset = os.path.join(fixtures, "dataset")
    p.output_dir = str(tmp_path / "result")
    p.method_name = method  # by name: the stand-in executable lists no methods
    p.display = "POINTS"
    return p


@pytest.mark.native
def test_reconstruct_runs_lumitree_and_imports_the_result(addon, fixtures, tmp_path):
    from conftest import ROOT
    _panel(fixtures, tmp_path)
    exe = os.path.join(ROOT, "build", "bin", "lumitree")
    assert bpy.ops.lumitree.reconstruct(executable=exe) == {"FINISHED"}
    obj = bpy.data.objects["lumitree diffuse"]
    assert len(obj.data.vertices) > 1000
    assert obj["lumitree_method"] == "diffuse"
    for f in ("model.lumitree", "model.ply", "metrics.json"):
        assert os.path.isfile(tmp_path / "result" / f), f
    assert sum(o.type == "CAMERA" for o in bpy.data.objects) == 72


@pytest.mark.native
def test_the_method_menu_is_the_executables_registry(addon):
    import json
    import subprocess
    from conftest import ROOT
    from lumitree import ui_compare
    exe = os.path.join(ROOT, "build", "bin", "lumitree")
    listed = json.loads(subprocess.run([exe, "methods", "--json"], capture_output=True, text=True,
                                       check=True).stdout)
    p = bpy.context.scene.lumitree_compare
    items = ui_compare._method_items(p, bpy.context)
    assert [i[0] for i in items] == [m["name"] for m in listed["methods"]]
    assert "global" in [i[0] for i in items]
    assert p.method == listed["default"]  # nothing chosen yet
    for m in listed["methods"]:
        p.method = m["name"]
        assert (p.method, p.method_name) == (m["name"], m["name"])
    with pytest.raises(TypeError):
        p.method = "no-such-method"


def _stand_in(tmp_path, fixtures, fail_at=None):
    """A shell script that behaves like lumitree: progress lines on stderr, then the outputs."""
    script = tmp_path / "fake-lumitree"
    ply = os.path.join(fixtures, "model.ply")
    fail = (f'[ "$1" = "{fail_at}" ] && {{ echo "lumitree: error: $1: injected failure" >&2; '
            'exit 3; }\n') if fail_at else ""
    script.write_text(f"""#!/bin/sh
{fail}out=""
prev=""
for a in "$@"; do
  [ "$prev" = "-o" ] && out="$a"; [ "$prev" = "--json" ] && out="$a"; prev="$a"
done
for i in 1 2 3; do echo "$1 step $i/3" >&2; done
case "$1" in
  reconstruct) echo model > "$out" ;;
  export) cp "{ply}" "$out" ;;
  render) mkdir -p "$out" ;;
  compare) echo '{{"views": []}}' > "$out" ;;
esac
""")
    script.chmod(script.stat().st_mode | stat.S_IEXEC)
    return str(script)


def test_reconstruct_with_a_stand_in_executable_imports_its_ply(addon, fixtures, tmp_path):
    _panel(fixtures, tmp_path, "phong")
    assert bpy.ops.lumitree.reconstruct(executable=_stand_in(tmp_path, fixtures)) == {"FINISHED"}
    assert "lumitree phong" in bpy.data.objects


def test_a_failing_step_is_reported_with_lumitrees_message(addon, fixtures, tmp_path):
    _panel(fixtures, tmp_path)
    before = datablock_counts()
    with pytest.raises(RuntimeError, match="lumitree render failed: .*injected failure"):
        bpy.ops.lumitree.reconstruct(executable=_stand_in(tmp_path, fixtures, fail_at="render"))
    assert datablock_counts() == before


def test_a_missing_executable_is_reported(addon, fixtures, tmp_path):
    _panel(fixtures, tmp_path)
    before = datablock_counts()
    with pytest.raises(RuntimeError, match="executable not found.*Preferences"):
        bpy.ops.lumitree.reconstruct(executable=str(tmp_path / "no-such-lumitree"))
    assert datablock_counts() == before


def test_a_missing_dataset_is_reported(addon, fixtures, tmp_path):
    p = _panel(fixtures, tmp_path)
    p.dataset = str(tmp_path / "nowhere")
    with pytest.raises(RuntimeError, match="no transforms.json"):
        bpy.ops.lumitree.reconstruct(executable=_stand_in(tmp_path, fixtures))
