"""The fitted methods end to end on tiny datasets made by the add-on (64 px, 8 spp)."""
import json

import pytest

from e2e_cli import lumitree, method_names

METHODS = method_names()  # every registered method, so a new one is tested without listing it


def run(tmp_path, dataset, method):
    model = tmp_path / f"{method}.lumitree"
    lumitree("reconstruct", dataset, "-o", model, "--method", method,
             "--timings", tmp_path / f"{method}.timings.json")
    lumitree("render", model, "--dataset", dataset, "--split", "test", "-o", tmp_path / method)
    lumitree("compare", tmp_path / method, "--dataset", dataset, "--split", "test",
             "--json", tmp_path / f"{method}.json")
    info = json.loads(lumitree("info", model).stdout)
    return json.loads((tmp_path / f"{method}.json").read_text())["mean"], info


@pytest.fixture(scope="module")
def glossy(datasets, tmp_path_factory):
    out = tmp_path_factory.mktemp("glossy_fit")
    return {m: run(out, datasets["glossy_spheres"], m) for m in METHODS}


def test_lobes_beat_diffuse_on_highlights(glossy):
    # Measured on this tiny dataset: highlight PSNR diffuse 14.3 dB, phong and auto 15.2 dB (the
    # per-point fits cannot see sharp highlights between 64 px ring views; README.md,
    # "Status", has 256 px). The bound keeps half of the measured margin.
    diffuse = glossy["diffuse"][0]["highlight_psnr"]
    assert {"phong", "auto", "global"} <= set(method_names("phong_lobes"))
    for m in method_names("phong_lobes"):
        assert glossy[m][0]["highlight_psnr"] > diffuse + 0.4, (m, glossy[m][0], diffuse)
    # phong stores few lobes: only leaves whose samples change with direction. auto and global
    # predict a lobe on every lit leaf of a glossy material (measured 0.063 per leaf), and store
    # it as the leaf's normal, material and lights (7 bytes), not as a lobe.
    assert 0.0 < glossy["phong"][1]["lobes_per_leaf_mean"] < 0.05
    assert 0.0 < glossy["global"][1]["lobes_per_leaf_mean"] < 0.2


def test_every_method_renders_finite_metrics_and_sizes(glossy):
    for m, (mean, info) in glossy.items():
        for k in ("psnr", "ssim", "yee_fail_fraction", "highlight_psnr"):
            assert mean[k] is not None and mean[k] == mean[k], (m, k)
        assert info["method"] == m
    # Storage: a lobe model of this scene is close to diffuse size; SH pays 9 / 16 coefficients
    # on top of the common 24 bytes and the surfel.
    b = {m: glossy[m][1]["bytes_per_leaf"] - glossy[m][1]["surfel_bytes_per_leaf"] for m in METHODS}
    assert b["diffuse"] < b["auto"] < 1.5 * b["diffuse"]
    assert b["sh2"] == pytest.approx(24 + 9 * 12, abs=0.1)
    assert b["sh3"] == pytest.approx(24 + 16 * 12, abs=0.1)
    assert b["auto"] < b["sh3"] / 3


def test_auto_stores_almost_no_lobes_on_a_diffuse_scene(datasets, tmp_path):
    _, info = run(tmp_path, datasets["diffuse_only"], "auto")
    # Measured: 0.003 lobes per leaf (Cycles noise at 8 spp on shadow edges).
    assert info["lobes_per_leaf_mean"] < 0.01
    timings = json.loads((tmp_path / "auto.timings.json").read_text())
    assert timings["fit"]["skipped_flat"] > 0.95 * timings["fit"]["leaves"]
    assert timings["fit"]["fallbacks"] == 0


def test_auto_is_never_below_diffuse_or_phong(glossy):
    psnr = {m: glossy[m][0]["psnr"] for m in ("diffuse", "phong", "auto")}
    print(f"glossy_spheres test views: {psnr}")
    # Measured at 64 px, 8 spp: diffuse 28.63, phong 28.23, auto 28.96 dB. Before auto chose each
    # material's lobes on the held-out views (scene/lobe_choice.h) it scored 28.41, below diffuse.
    assert psnr["auto"] >= psnr["diffuse"] and psnr["auto"] >= psnr["phong"], psnr


def test_auto_keeps_only_the_lobes_the_held_out_views_prefer(datasets, tmp_path):
    ds = datasets["diffuse_only"]
    psnr = {m: run(tmp_path, ds, m)[0]["psnr"] for m in ("diffuse", "auto")}
    choices = json.loads((tmp_path / "auto.timings.json").read_text())["global"]["lobe_choices"]
    # One choice per material, and one for the leaves in no material (material null); each
    # judged one takes its cheapest source.
    assert choices and choices[-1]["material"] is None
    for c in choices:
        costs = {"none": c["cost_none"], "per_point": c["cost_per_point"]}
        if c["cost_scene"] is not None:
            costs["scene"] = c["cost_scene"]
        if c["samples"] > 0:
            assert costs[c["chosen"]] == min(costs.values()), c
    assert any(c["chosen"] == "none" and c["cost_per_point"] > c["cost_none"] for c in choices)
    print(f"diffuse_only test views: {psnr}")
    # Measured at 64 px, 8 spp: diffuse 30.50, auto 30.56 dB (29.92 when auto kept every leaf's
    # per-point lobes: lobes on shadow edges lit stray specks in the test views).
    assert psnr["auto"] >= psnr["diffuse"], psnr


def test_lobe_export_carries_every_parameter(datasets, tmp_path):
    model = tmp_path / "auto.lumitree"
    lumitree("reconstruct", datasets["glossy_spheres"], "-o", model, "--method", "auto")
    lumitree("export", model, "-o", tmp_path / "auto.ply")
    header = (tmp_path / "auto.ply").read_bytes().split(b"end_header\n", 1)[0].decode()
    props = [line.split()[-1] for line in header.splitlines() if line.startswith("property")]
    assert props[:13] == ["x", "y", "z", "red", "green", "blue", "nx", "ny", "nz", "radius",
                          "bg_r", "bg_g", "bg_b"]
    assert props[13] == "lobe_count"
    for k in (0, 1):
        for f in ("dir_x", "dir_y", "dir_z", "r", "g", "b", "exponent"):
            assert f"lobe{k}_{f}" in props
