"""Sharded capture: `render-dataset --shard I/N` renders share I of the views, and `lumitree
dataset merge` joins the N shards into the dataset one capture writes (native/README.md, "Sharded
capture")."""
import json
import os
import subprocess

import numpy as np
import OpenImageIO as oiio
import pytest

from e2e_cli import RENDER_DATASET, ROOT, lumitree, refused

SCENE = os.path.join(ROOT, "example_scenes", "glossy_spheres.py")
# 10 views of 16 px: five Blender runs in about ten seconds.
SMALL = ["--resolution", "16", "--samples", "4", "--rings", "2", "--per-ring", "4",
         "--test-views", "2"]
# Cycles is not bit-for-bit repeatable: two unsharded captures of this scene differ in colour and
# normal channels by up to 9e-8 relative (1 ulp; depth and position are identical). Ten times
# that is the bound for "the same image".
CYCLES_REPEAT_REL = 1e-6


def capture(out, *extra):
    subprocess.run([RENDER_DATASET, SCENE, "-o", str(out), *SMALL, *extra], check=True,
                   capture_output=True, timeout=600)
    return out


@pytest.fixture(scope="module")
def shards(tmp_path_factory):
    root = tmp_path_factory.mktemp("shards")
    whole = capture(root / "whole")
    parts = [capture(root / f"s{i}", "--shard", f"{i}/4") for i in range(1, 5)]
    return root, whole, parts


def without_run_times(doc):
    """The document without what differs between runs: wall times."""
    doc["lumitree"].pop("timing", None)
    for frame in doc["frames"]:
        frame.pop("render_seconds", None)
    return doc


def read_exr(path):
    image = oiio.ImageInput.open(str(path))
    try:
        return image.spec().channelnames, image.read_image(format=oiio.FLOAT)
    finally:
        image.close()


def test_the_shards_hold_disjoint_shares_named_as_in_the_whole_capture(shards):
    _, whole, parts = shards
    names = [f["file_path"] for f in json.loads((whole / "transforms.json").read_text())["frames"]]
    seen = []
    for i, part in enumerate(parts, start=1):
        doc = json.loads((part / "transforms.json").read_text())
        assert doc["lumitree"]["shard"] == {"index": i, "count": 4, "views": len(names)}
        indices = [f["index"] for f in doc["frames"]]
        assert indices == [n for n in range(len(names)) if n % 4 == i - 1]
        seen += [f["file_path"] for f in doc["frames"]]
    assert sorted(seen) == sorted(names)


def test_four_merged_shards_equal_one_capture(shards, tmp_path):
    _, whole, parts = shards
    merged = tmp_path / "merged"
    proc = lumitree("dataset", "merge", *parts[::-1], "-o", merged)  # any order
    assert proc.stderr == ""
    a = without_run_times(json.loads((whole / "transforms.json").read_text()))
    b = without_run_times(json.loads((merged / "transforms.json").read_text()))
    assert a == b
    # The merged machine time is the shards' sum.
    total = sum(json.loads((p / "transforms.json").read_text())["lumitree"]["timing"]
                ["render_seconds"] for p in parts)
    timing = json.loads((merged / "transforms.json").read_text())["lumitree"]["timing"]
    assert timing["render_seconds"] == pytest.approx(total)
    for frame in a["frames"]:
        names_a, pix_a = read_exr(whole / frame["file_path"])
        names_b, pix_b = read_exr(merged / frame["file_path"])
        assert names_a == names_b
        rel = np.abs(pix_a - pix_b) / np.maximum(np.abs(pix_a), 1.0)
        assert rel.max() <= CYCLES_REPEAT_REL, (frame["file_path"], rel.max())
    # And it is a dataset like any other.
    lumitree("reconstruct", merged, "-o", tmp_path / "m.lt", "--method", "diffuse")


def edited(part, root, name, edit):
    """A copy of shard `part` whose transforms.json `edit` changed."""
    out = root / name
    subprocess.run(["cp", "-r", str(part), str(out)], check=True)
    doc = json.loads((out / "transforms.json").read_text())
    edit(doc)
    (out / "transforms.json").write_text(json.dumps(doc))
    return out


def test_merge_refuses_what_is_not_one_whole_capture(shards, tmp_path):
    root, whole, parts = shards
    s1, s2, s3, s4 = parts
    work = tmp_path / "work"
    work.mkdir()
    other = edited(s2, work, "other", lambda d: d["lumitree"].update(samples=64))
    light = edited(s3, work, "light",
                   lambda d: d["lumitree"]["truth"]["lights"][0].update(energy_w=1.0))
    # A key with dots in it, as material names have.
    rough = edited(s3, work, "rough", lambda d: d["lumitree"]["truth"]["materials"]
                   ["glossy_r0.55"].update(roughness=0.9))
    stray = edited(s4, work, "stray", lambda d: d["frames"][0].update(index=0))
    lost = edited(s4, work, "lost", lambda d: d["frames"].pop())
    out = str(work / "out")
    cases = [
        ((s1, s2, s3), "share 4/4 is missing"),
        ((s1, s2, s2, s4), "share 2 given twice"),
        ((s1, other, s3, s4), "other/transforms.json: lumitree.samples: 64, but"),
        ((s1, s2, light, s4), "light/transforms.json: lumitree.truth.lights[0].energy_w: 1.0"),
        ((s1, s2, rough, s4),
         "rough/transforms.json: lumitree.truth.materials.glossy_r0.55.roughness: 0.9, but"),
        ((s1, s2, s3, stray),
         "stray/transforms.json: frames[0].index: view 0 belongs to share 1/4"),
        ((s1, s2, s3, lost), "lost/transforms.json: frames: view"),
        ((s1, s2, s3, whole), "whole/transforms.json: lumitree.shard: missing"),
    ]
    for shard_list, expect in cases:
        refused(("dataset", "merge", *shard_list, "-o", out), work, expect)
        assert not os.path.exists(out)
    # The output may not be a shard, nor lie in one.
    refused(("dataset", "merge", *parts, "-o", s1 / "x"), root, "lies in shard")
    # A missing view file.
    gap = work / "gap"
    subprocess.run(["cp", "-r", str(s2), str(gap)], check=True)
    next(gap.rglob("*.exr")).unlink()
    refused(("dataset", "merge", s1, gap, s3, s4, "-o", out), work, ": missing (frames[")


def test_an_existing_output_is_replaced_only_when_asked(shards, tmp_path):
    _, _, parts = shards
    out = tmp_path / "out"
    out.mkdir()
    (out / "keep.txt").write_text("mine")
    refused(("dataset", "merge", *parts, "-o", out), tmp_path, "use --overwrite")
    assert (out / "keep.txt").read_text() == "mine"
    lumitree("dataset", "merge", *parts, "-o", out, "--overwrite")
    assert not (out / "keep.txt").exists() and (out / "transforms.json").is_file()
    assert not [p for p in tmp_path.iterdir() if p.name != "out"]


def test_a_shard_is_not_reconstructed_alone(shards, tmp_path):
    _, _, parts = shards
    line = refused(("reconstruct", parts[0], "-o", tmp_path / "m.lt"), tmp_path,
                   "lumitree.shard: share 1/4 of a capture; join the shards first")
    assert "s1/transforms.json" in line
    refused(("dataset", "partition", parts[0], "-o", tmp_path / "plan.json"), tmp_path,
            "lumitree.shard: one share of a capture; join the shards first")


def test_render_dataset_refuses_a_bad_shard(tmp_path):
    for bad, expect in (("5/4", "shard must be I/N"), ("0/4", "shard must be I/N"),
                        ("two", "--shard: expected I/N")):
        proc = subprocess.run([RENDER_DATASET, SCENE, "-o", str(tmp_path / "d"), *SMALL,
                               "--shard", bad], capture_output=True, text=True, timeout=600)
        assert proc.returncode != 0
        errors = [ln for ln in proc.stderr.splitlines() if "error" in ln]
        assert len(errors) == 1 and expect in errors[0], proc.stderr
        assert not (tmp_path / "d").exists()
