"""Reconstruction within a memory budget (native/README.md, "Bounded memory"): a budget too small
for the samples builds and fits the light field a bucket of leaves at a time, through scratch
files, and the model equals the in-memory one byte for byte. A scene fit holds its glossy
materials' samples at once, in a quarter of the budget, or says in one line that it cannot."""
import json
import subprocess

from e2e_cli import LUMITREE, lumitree


def _methods():
    methods = json.loads(subprocess.run([LUMITREE, "methods", "--json"], capture_output=True,
                                        text=True, check=True).stdout)["methods"]
    return [m["name"] for m in methods]


def _reconstruct(ds, out, method, *budget):
    timings = out.with_suffix(".json")
    lumitree("reconstruct", ds, "-o", out, "--method", method, "--timings", timings, *budget)
    return json.loads(timings.read_text())


def test_a_tiny_budget_forces_buckets_and_changes_no_byte(datasets, tmp_path):
    # 4 MiB: buckets of 26 214 samples (a quarter of the budget at 40 bytes a sample), so the
    # 64-px capture's 0.21 M samples take 9 (measured); the scene fits' glossy samples (under
    # 37 000 there) fit their quarter.
    for method in _methods():
        whole = _reconstruct(datasets["glossy_spheres"], tmp_path / f"{method}.lt", method)
        bucketed = _reconstruct(datasets["glossy_spheres"], tmp_path / f"{method}.b.lt", method,
                                "--max-memory", "4")
        assert whole["buckets"] == 0
        assert bucketed["buckets"] >= 3, method
        assert bucketed["max_memory_mib"] == 4
        assert ((tmp_path / f"{method}.lt").read_bytes()
                == (tmp_path / f"{method}.b.lt").read_bytes()), method
    # Scratch files are unlinked as soon as they are made: only models and timings remain.
    assert {p.suffix for p in tmp_path.iterdir()} == {".lt", ".json"}


def test_a_scene_fit_whose_glossy_samples_exceed_it_is_one_error(datasets, tmp_path):
    out = tmp_path / "auto.lt"
    proc = lumitree("reconstruct", datasets["glossy_spheres"], "-o", out, "--method", "auto",
                    "--max-memory", "1", check=False)
    assert proc.returncode != 0
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1, lines
    assert "--max-memory: the scene fit needs the samples of its glossy materials" in lines[0]
    assert not out.exists() and list(tmp_path.iterdir()) == []
