"""`lumitree normals` on a tiny rendered dataset: estimated leaf normals against the Normal pass."""
import json

from e2e_cli import lumitree


def test_leaf_normals_match_the_normal_pass(datasets, tmp_path):
    out = tmp_path / "normals.json"
    lumitree("normals", datasets["glossy_spheres"], "--json", out)
    stats = json.loads(out.read_text())
    assert stats["fallbacks"] == 0
    smooth, edge = stats["smooth"], stats["edge"]
    assert smooth["leaves"] > 50 * edge["leaves"] > 0
    # Measured at 64 px (leaves of 0.075 m on spheres of radius 0.4 m): smooth median 0.0 deg
    # (the floor dominates), p90 4.5 deg; curved leaves (the spheres) median 3.9 deg, p90 31 deg:
    # the 5-leaf neighbourhood spans the sphere's radius. At 256 px the curved median is 0.5 deg
    # (README.md, "Methods"). Edge leaves: median 3.3 deg, p90 27 deg. The goal is 2 deg on smooth
    # surfaces.
    curved = stats["smooth_curved"]
    assert smooth["median_deg"] <= 2.0
    assert smooth["p90_deg"] <= 8.0
    assert curved["leaves"] > 1000 and curved["median_deg"] < 6.0
    assert stats["smooth_flat"]["median_deg"] < 0.1
    assert edge["p90_deg"] > smooth["p90_deg"]


def test_normals_of_a_missing_dataset_is_one_error_line(tmp_path):
    proc = lumitree("normals", tmp_path / "nowhere", check=False)
    assert proc.returncode != 0
    assert proc.stderr.count("\n") == 1 and "nowhere" in proc.stderr
