"""A reconstruction in parts (native/README.md, "Parts"): `lumitree dataset partition` plans runs
of coarse cells, `reconstruct --partition PLAN --part I` fits each in its own process, and
`lumitree join` puts the model together, byte for byte the model of one run. What is not one
whole set of parts of one plan is refused in one line, and nothing is written."""
import json
import shutil

import pytest

from e2e_cli import lumitree, method_names, refused


def fit_parts(ds, plan, method, out, count):
    parts = []
    for i in range(1, count + 1):
        part = out / f"{method}.{i}.part"
        timings = out / f"{method}.{i}.json"
        lumitree("reconstruct", ds, "-o", part, "--method", method, "--partition", plan,
                 "--part", i, "--timings", timings)
        assert json.loads(timings.read_text())["part"]["index"] == i
        parts.append(part)
    return parts


@pytest.fixture(scope="module")
def planned(datasets, tmp_path_factory):
    out = tmp_path_factory.mktemp("parts")
    ds = datasets["glossy_spheres"]
    plan = out / "plan.json"
    lumitree("dataset", "partition", ds, "--parts", "3", "-o", plan)
    return ds, plan, out


def test_the_plan_splits_the_samples_into_runs_of_about_equal_size(planned):
    _, plan, _ = planned
    doc = json.loads(plan.read_text())
    parts = doc["parts"]
    assert len(parts) == 3 and parts[0]["first_cell"] == 0
    assert parts[-1]["end_cell"] == 8 ** doc["coarse_levels"]
    assert sum(p["samples"] for p in parts) == doc["samples"]
    # Parts close at cell boundaries; at 64 px a coarse cell holds up to a few thousand of the
    # capture's 0.2 M samples (measured), so each part is within 10% of a third.
    for p in parts:
        assert abs(p["samples"] - doc["samples"] / 3) < 0.1 * doc["samples"] / 3, parts


def test_joined_parts_equal_one_run_byte_for_byte(planned):
    ds, plan, out = planned
    per_point = [m for m in method_names() if m not in method_names("scene_fit")]
    assert "diffuse" in per_point and "phong" in per_point
    for method in per_point:
        whole = out / f"{method}.whole.lt"
        lumitree("reconstruct", ds, "-o", whole, "--method", method)
        parts = fit_parts(ds, plan, method, out, 3)
        joined = out / f"{method}.joined.lt"
        # In any order: the parts say which they are.
        lumitree("join", plan, *reversed(parts), "-o", joined)
        assert joined.read_bytes() == whole.read_bytes(), method
        assert json.loads(lumitree("info", joined).stdout)["leaves"] > 0


def test_parts_read_the_samples_the_plan_wrote_and_join_to_the_same_bytes(planned, tmp_path):
    ds, plan, _ = planned
    with_samples = tmp_path / "plan.json"
    lumitree("dataset", "partition", ds, "--parts", "3", "-o", with_samples, "--part-samples")
    doc = json.loads(with_samples.read_text())
    # The same cells and counts as the plan that decodes (the views are decoded once, not twice).
    plain = json.loads(plan.read_text())
    for p, q in zip(doc["parts"], plain["parts"]):
        assert {k: p[k] for k in q} == q
    files = [tmp_path / p["samples_file"] for p in doc["parts"]]
    assert [f.name for f in files] == [f"plan.json.{i}.samples" for i in (1, 2, 3)]
    # A 16-byte header, then 28 bytes for each sample the part holds, halo included.
    for p, f in zip(doc["parts"], files):
        assert f.stat().st_size == 16 + 28 * p["held_samples"]
    for method in ("diffuse", "phong"):
        parts = fit_parts(ds, with_samples, method, tmp_path, 3)
        for i in (1, 2, 3):
            timing = json.loads((tmp_path / f"{method}.{i}.json").read_text())["part"]
            assert timing["samples_file"] == f"plan.json.{i}.samples"
        joined, whole = tmp_path / f"{method}.joined.lt", tmp_path / f"{method}.whole.lt"
        lumitree("join", with_samples, *parts, "-o", joined)
        lumitree("reconstruct", ds, "-o", whole, "--method", method)
        assert joined.read_bytes() == whole.read_bytes(), method
    # A part under a tiny budget reads its file into buckets, to the same bytes.
    bounded = tmp_path / "bounded.part"
    lumitree("reconstruct", ds, "-o", bounded, "--method", "phong", "--partition", with_samples,
             "--part", 2, "--max-memory", 2)
    assert bounded.read_bytes() == (tmp_path / "phong.2.part").read_bytes()
    # The plan that decodes leaves the parts decoding.
    decoding = tmp_path / "decoding.json"
    lumitree("reconstruct", ds, "-o", tmp_path / "decoding.part", "--method", "diffuse",
             "--partition", plan, "--part", 1, "--timings", decoding)
    assert json.loads(decoding.read_text())["part"]["samples_file"] is None


def test_a_parts_samples_file_cut_short_damaged_or_missing_is_refused(planned, tmp_path):
    ds, _, _ = planned
    plan = tmp_path / "plan.json"
    lumitree("dataset", "partition", ds, "--parts", "3", "-o", plan, "--part-samples")
    first = tmp_path / "plan.json.1.samples"
    whole = first.read_bytes()
    part = ("reconstruct", ds, "-o", tmp_path / "x.part", "--method", "diffuse", "--partition",
            plan, "--part", 1)
    first.write_bytes(whole[:-28])
    line = refused(part, tmp_path, f"{first}: ")
    assert "parts[0].samples_file" in line and "plan the partition again" in line, line
    damaged = bytearray(whole)
    damaged[16 + 28 * 1000 + 2] ^= 0xff
    first.write_bytes(bytes(damaged))
    refused(part, tmp_path, "do not hash to the plan's samples_fnv1a64")
    first.unlink()
    refused(part, tmp_path, "cannot open the part's samples (parts[0].samples_file)")
    # A plan moved away from its samples finds none beside it.
    moved = tmp_path / "moved"
    moved.mkdir()
    shutil.copy(plan, moved / "plan.json")
    refused(("reconstruct", ds, "-o", moved / "x.part", "--method", "diffuse", "--partition",
             moved / "plan.json", "--part", 2), moved, "cannot open the part's samples")


def test_a_part_within_a_tiny_budget_is_built_in_buckets_to_the_same_bytes(planned, tmp_path):
    ds, plan, out = planned
    doc = json.loads(plan.read_text())
    for p in doc["parts"]:
        assert p["samples"] <= p["held_samples"] <= doc["samples"], p
    for method in ("diffuse", "phong"):
        in_memory = fit_parts(ds, plan, method, tmp_path, 3)
        for i, part in enumerate(in_memory, start=1):
            bounded = tmp_path / f"{method}.{i}.b.part"
            timings = tmp_path / f"{method}.{i}.b.json"
            # 2 MiB: buckets of 13 107 samples (a quarter of the budget at 40 bytes a sample),
            # so each part's 95 000-119 000 held samples at 64 px take 8-10 (measured).
            lumitree("reconstruct", ds, "-o", bounded, "--method", method, "--partition", plan,
                     "--part", i, "--max-memory", 2, "--timings", timings)
            assert json.loads(timings.read_text())["buckets"] >= 3, (method, i)
            assert json.loads((tmp_path / f"{method}.{i}.json").read_text())["buckets"] == 0
            assert bounded.read_bytes() == part.read_bytes(), (method, i)
    # Scratch files are unlinked as soon as they are made: only parts and timings remain.
    assert {p.suffix for p in tmp_path.iterdir()} == {".part", ".json"}


def test_a_scene_fit_is_refused(planned, tmp_path):
    ds, plan, _ = planned
    for method in method_names("scene_fit"):
        refused(("reconstruct", ds, "-o", tmp_path / "a.part", "--method", method,
                 "--partition", plan, "--part", 1), tmp_path,
                "fits lights and materials across the whole scene")


def test_what_is_not_one_whole_set_of_parts_is_refused(planned, datasets, tmp_path):
    ds, plan, out = planned
    parts = fit_parts(ds, plan, "diffuse", tmp_path, 3)
    model = tmp_path / "m.lt"
    refused(("join", plan, parts[0], parts[2], "-o", model), tmp_path, "part 2 of 3 not given")
    refused(("join", plan, parts[0], parts[0], parts[1], parts[2], "-o", model), tmp_path,
            "part 1 given twice")
    other = tmp_path / "other.json"
    lumitree("dataset", "partition", ds, "--parts", "2", "-o", other)
    refused(("join", other, *parts, "-o", model), tmp_path, "a part of another partition")
    # A part is no model, and a model no part.
    for command in (("info", parts[0]),
                    ("render", parts[0], "--dataset", ds, "-o", tmp_path / "r")):
        refused(command, tmp_path, "one part of a partitioned reconstruction, not a model")
    lumitree("reconstruct", ds, "-o", model, "--method", "diffuse")
    refused(("join", plan, model, parts[1], parts[2], "-o", tmp_path / "j.lt"), tmp_path,
            "not a part of a partitioned reconstruction")
    # A plan for another dataset, another voxel or a part beyond the plan's.
    refused(("reconstruct", datasets["two_lights"], "-o", tmp_path / "x.part", "--method",
             "diffuse", "--partition", plan, "--part", 1), tmp_path, "planned for another dataset")
    refused(("reconstruct", ds, "-o", tmp_path / "x.part", "--method", "diffuse", "--voxel-scale",
             "2", "--partition", plan, "--part", 1), tmp_path, "voxel_scale: planned with")
    refused(("reconstruct", ds, "-o", tmp_path / "x.part", "--method", "diffuse", "--partition",
             plan, "--part", 4), tmp_path, "--part: expected 1 to 3")
    # A halo narrower than the surfels' growth reaches would change the part's own leaves.
    narrow = tmp_path / "narrow.json"
    doc = json.loads(plan.read_text())
    doc["halo_leaves"] = 3
    narrow.write_text(json.dumps(doc))
    refused(("reconstruct", ds, "-o", tmp_path / "x.part", "--method", "diffuse", "--partition",
             narrow, "--part", 1), tmp_path, "halo_leaves: 3, but these surfel options reach 7")
    proc = lumitree("reconstruct", ds, "-o", tmp_path / "x.part", "--part", "1", check=False)
    assert proc.returncode != 0 and "give both or neither" in proc.stderr
    # The join refuses to write over its own inputs.
    refused(("join", plan, *parts, "-o", parts[0]), tmp_path, "-o")
