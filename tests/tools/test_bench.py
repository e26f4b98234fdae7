"""tools/bench: the Pareto front, a tiny sweep's outputs, and resuming an interrupted sweep."""
import csv
import json
import os
import re
import sys

import pytest

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", ".."))
sys.path.insert(0, os.path.join(ROOT, "tools"))

from lumitree_bench.pareto import pareto_front  # noqa: E402
from lumitree_bench.report import COLUMNS, write_report  # noqa: E402
from lumitree_bench.sweep import Capture, Setting, run_sweep  # noqa: E402

SCENE = os.path.join(ROOT, "example_scenes", "glossy_spheres.py")


def test_pareto_front_hand_made():
    # (cost, error): 0 and 2 are on the front; 1 is dominated by 0; 3 ties 2 exactly (kept);
    # 4 is cheapest but worst (on the front); 5 has a NaN (never on it).
    pts = [(1.0, 5.0), (2.0, 6.0), (3.0, 1.0), (3.0, 1.0), (0.5, 9.0), (float("nan"), 0.0)]
    assert pareto_front(pts) == [4, 0, 2, 3]
    assert pareto_front([]) == []
    assert pareto_front([(1.0, 1.0)]) == [0]
    # Equal cost, different error: only the better one.
    assert pareto_front([(1.0, 2.0), (1.0, 1.0)]) == [1]


@pytest.fixture(scope="module")
def tiny(tmp_path_factory):
    out = tmp_path_factory.mktemp("bench")
    cap = Capture(rings=1, per_ring=4, resolution=32, samples=2, test_views=2)
    settings = [Setting(cap, "diffuse"), Setting(cap, "auto")]
    messages = []
    rows = run_sweep(SCENE, str(out), settings, progress=messages.append)
    report = write_report(rows, str(out), grid_views=1)
    return out, settings, rows, report, messages


def test_tiny_sweep_writes_valid_tables_plots_and_html(tiny):
    out, settings, rows, report, _ = tiny
    with open(out / "results.csv") as f:
        table = list(csv.DictReader(f))
    assert len(table) == 2
    assert list(table[0].keys()) == COLUMNS
    assert {r["method"] for r in table} == {"diffuse", "auto"}
    for r in table:
        assert float(r["total_s"]) > 0 and float(r["bytes_per_leaf"]) > 0
        assert float(r["psnr"]) > 10  # a real comparison happened
    doc = json.loads((out / "results.json").read_text())
    assert len(doc["rows"]) == 2 and doc["columns"] == COLUMNS
    for png in ("pareto_time.png", "error_storage.png", "error_views.png", "time_stages.png"):
        assert (out / png).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n", png
    html = open(report).read()
    refs = re.findall(r"(?:src|href)='([^']+)'", html)
    assert len(refs) >= 4 + 2 * 4  # plots, tables, and per method 4 grid images of one view
    for ref in refs:
        assert not ref.startswith(("http:", "https:", "/")), ref  # self-contained
        assert (out / ref).is_file(), ref


def test_interrupted_sweep_redoes_only_missing_rows(tiny):
    out, settings, rows, _, _ = tiny
    row_files = sorted((out / "rows").glob("*.json"))
    assert len(row_files) == 2
    kept, lost = row_files
    kept_mtime = kept.stat().st_mtime_ns
    capture = out / rows[0]["dataset"] / "transforms.json"
    capture_mtime = capture.stat().st_mtime_ns
    lost.unlink()  # as if the sweep had been killed before this row finished
    messages = []
    again = run_sweep(SCENE, str(out), settings, progress=messages.append)
    assert len(again) == 2
    assert kept.stat().st_mtime_ns == kept_mtime
    assert lost.is_file()
    assert sum("done before, kept" in m for m in messages) == 1
    # The capture was cached: no dataset was rendered again.
    assert capture.stat().st_mtime_ns == capture_mtime
