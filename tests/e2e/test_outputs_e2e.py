"""No command writes onto one of its inputs or outside its output folder: each such call fails
with one line, and every input is byte for byte as it was."""
import json
import shutil

import pytest

from e2e_cli import diffuse_case, digest, lumitree


@pytest.fixture(scope="module")
def case(datasets, tmp_path_factory):
    root = tmp_path_factory.mktemp("outputs")
    ds, model = diffuse_case(datasets["diffuse_only"], root)
    lumitree("render", model, "--dataset", ds, "-o", root / "r", "--no-png")
    return ds, model, root


@pytest.mark.parametrize("args", [
    ("render", "{model}", "--dataset", "{ds}", "-o", "{ds}"),
    ("reconstruct", "{ds}", "-o", "{ds}/transforms.json"),
    ("reconstruct", "{ds}", "-o", "{ds}/train/000.exr"),
    ("reconstruct", "{ds}", "-o", "{root}/n.lt", "--timings", "{root}/n.lt"),
    ("export", "{model}", "-o", "{model}"),
    ("compare", "{root}/r", "--dataset", "{ds}", "--json", "{ds}/transforms.json"),
    ("compare", "{root}/r", "--dataset", "{ds}", "--json", "{root}/r/test/000.exr"),
    ("normals", "{ds}", "--json", "{ds}/transforms.json"),
])
def test_an_output_onto_an_input_is_refused(case, args):
    ds, model, root = case
    before = digest(root)
    proc = lumitree(*[a.format(ds=ds, model=model, root=root) for a in args], check=False)
    assert proc.returncode != 0
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1, proc.stderr
    assert "is an input of this command" in lines[0] or "is the model file" in lines[0], lines[0]
    assert digest(root) == before


@pytest.mark.parametrize("file_path", ["/tmp/elsewhere/000.exr", "../outside/000.exr",
                                       "train/../../000.exr"])
def test_a_frame_path_outside_the_dataset_is_refused(case, tmp_path, file_path):
    ds, model, _ = case
    bad = tmp_path / "bad"
    shutil.copytree(ds, bad)
    doc = json.loads((bad / "transforms.json").read_text())
    doc["frames"][0]["file_path"] = file_path
    (bad / "transforms.json").write_text(json.dumps(doc))
    proc = lumitree("render", model, "--dataset", bad, "-o", tmp_path / "out", check=False)
    assert proc.returncode != 0
    assert "frames[0].file_path" in proc.stderr and len(proc.stderr.strip().splitlines()) == 1
    assert not (tmp_path / "out").exists()
