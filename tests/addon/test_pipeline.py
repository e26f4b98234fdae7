"""The subprocess pipeline behind the Reconstruct operator, with scripted stand-ins."""
import os
import stat
import sys

import pytest

from lumitree.core.pipeline import Outputs, Pipeline, PipelineError, resolve_executable, steps


def _script(tmp_path, name, text):
    p = tmp_path / name
    p.write_text("#!/bin/sh\n" + text)
    p.chmod(p.stat().st_mode | stat.S_IEXEC)
    return str(p)


def test_progress_lines_drive_the_fraction_and_the_run_ends(tmp_path):
    exe = _script(tmp_path, "ok",
                  'for i in 1 2 3 4; do echo "fit leaves $i/4" >&2; sleep 0.1; done\n')
    seen = []
    Pipeline([("a", [exe]), ("b", [exe])]).run_to_end(lambda f, m: seen.append((f, m)))
    fractions = [f for f, _ in seen]
    assert fractions == sorted(fractions) and max(fractions) <= 1.0
    assert any(m.startswith("a: fit leaves") for _, m in seen)
    assert any(m.startswith("b: fit leaves") and 0.5 < f < 1.0 for f, m in seen)


def test_a_failure_stops_the_run_with_the_last_stderr_line(tmp_path):
    bad = _script(tmp_path, "bad",
                  'echo "lumitree: error: ds/transforms.json: field w" >&2\nexit 2\n')
    never = _script(tmp_path, "never", f"touch {tmp_path}/ran\n")
    with pytest.raises(PipelineError, match="lumitree a failed: .*field w"):
        Pipeline([("a", [bad]), ("b", [never])]).run_to_end()
    assert not (tmp_path / "ran").exists()


def test_cancel_terminates_the_running_step(tmp_path):
    slow = _script(tmp_path, "slow", "sleep 30\n")
    p = Pipeline([("a", [slow])])
    assert p.poll()
    p.cancel()
    assert not p.poll() and p.error == "cancelled"


def test_missing_executable_names_the_preference(tmp_path):
    with pytest.raises(PipelineError, match="not found.*Preferences"):
        resolve_executable(str(tmp_path / "absent"))
    assert os.path.samefile(resolve_executable(sys.executable), sys.executable)


def test_steps_run_reconstruct_export_render_compare(tmp_path):
    names = [label for label, _ in steps("/x/lumitree", "ds", Outputs(str(tmp_path)), "auto")]
    assert names == ["reconstruct", "export", "render", "compare"]
