"""--method global end to end: lights, materials and consistent highlights (64 px, 8 spp)."""
import json
import math
import os
import subprocess

import numpy as np
import OpenImageIO as oiio
import pytest

from e2e_cli import RENDER_DATASET, ROOT, lumitree, method_names, read_lumitree_ply
from test_fit_e2e import run


def _truth_lights(dataset):
    doc = json.loads((dataset / "transforms.json").read_text())
    return doc, [light["position"] for light in doc["lumitree"]["truth"]["lights"]]


def _relative_errors(estimated, truth, centre):
    out = []
    for t in truth:
        t = np.array(t)
        out.append(min(np.linalg.norm(np.array(e["position"]) - t) for e in estimated
                       if e["type"] == "point") / np.linalg.norm(t - centre))
    return out


@pytest.fixture(scope="module")
def two_lights(datasets, tmp_path_factory):
    out = tmp_path_factory.mktemp("two_lights_fit")
    return {m: run(out, datasets["two_lights"], m) for m in ("diffuse", "phong", "global")}, out


def test_global_finds_both_lights(two_lights, datasets):
    _, info = two_lights[0]["global"]
    _, truth = _truth_lights(datasets["two_lights"])
    assert len(info["lights"]) == 2
    errors = _relative_errors(info["lights"], truth, np.array([0.0, 0.0, 0.8]))
    # Measured at 64 px: 17% and 14% of the light's distance. Both estimates sit nearer the
    # sphere than the lights (rough GGX lobes peak off the mirror direction, towards grazing).
    # At 256 px (README.md, "Status") the error is 1.3%; the goal there is 5%.
    assert max(errors) < 0.3, errors
    assert any(m["specular"] for m in info["materials"])


def test_info_holds_the_lights_to_the_captures_truth(two_lights, datasets):
    model = two_lights[1] / "global.lumitree"
    info = json.loads(lumitree("info", model, "--dataset", datasets["two_lights"]).stdout)
    report = info["lights_against_truth"]
    assert (report["true"], report["estimated"], report["matched"]) == (2, 2, 2), report
    matches = [light["match"] for light in report["lights"]]
    assert sorted(m["estimate"] for m in matches) == [0, 1]
    # The same bound as the test above (measured 17% and 14% there, from another centre).
    assert all(m["estimated_type"] == "point" and m["relative_position_error"] < 0.3
               for m in matches), report
    bad = lumitree("info", model, "--dataset", two_lights[1], check=False)
    assert bad.returncode != 0 and len(bad.stderr.strip().splitlines()) == 1, bad.stderr


def test_three_lights_placed_by_their_highlights(datasets, tmp_path):
    """three_lights: one convex sphere fixes each light's direction but hardly its distance, so
    the rays of the per-point peaks place two of them far off; refined on the samples, with the
    held-out views keeping the refinement, each lands near its place."""
    _, info = run(tmp_path, datasets["three_lights"], "global")
    _, truth = _truth_lights(datasets["three_lights"])
    assert [light["type"] for light in info["lights"]] == ["point"] * 3, info["lights"]
    errors = _relative_errors(info["lights"], truth, np.array([0.0, 0.0, 0.8]))
    # Measured at 64 px: 5.1%, 6.8% and 9.1% of the light's distance (from the rays alone: 13%,
    # 64% and 124%).
    assert max(errors) < 0.15, errors


def test_global_beats_phong_on_highlights_in_test_views(two_lights):
    phong, glob = two_lights[0]["phong"][0], two_lights[0]["global"][0]
    # Measured: phong 15.8 dB, global 21.2 dB; the bound keeps half of the margin.
    assert glob["highlight_psnr"] > phong["highlight_psnr"] + 2.7, (phong, glob)
    assert glob["psnr"] >= phong["psnr"] - 0.1


def _worst_bright_patch_share(dataset, out, method):
    """The largest share of surface pixels, over the extrapolation views, where the render of
    `method` (in out/method) is brighter than the truth by a quarter of the range."""
    doc, _ = _truth_lights(dataset)
    over = []
    for f in doc["frames"]:
        if f.get("kind") != "extrapolation":
            continue
        stem = f["file_path"].rsplit(".", 1)[0]
        r = oiio.ImageBuf(str(out / method / (stem + ".exr"))).get_pixels(oiio.FLOAT)[..., :3]
        t = oiio.ImageBuf(str(dataset / f["file_path"]))
        names = t.spec().channelnames
        idx = [next(i for i, n in enumerate(names) if n.endswith("Combined." + c)) for c in "RGBA"]
        t = t.get_pixels(oiio.FLOAT)[..., idx]
        surface = t[..., 3] >= 0.5
        bright = np.clip(r, 0, 1).max(axis=2) > np.clip(t[..., :3], 0, 1).max(axis=2) + 0.25
        over.append(np.mean(bright[surface]))
    return max(over)


def test_extrapolation_views_show_no_bright_patches(two_lights, datasets):
    runs, out = two_lights
    worst = {m: _worst_bright_patch_share(datasets["two_lights"], out, m)
             for m in ("diffuse", "phong", "global")}
    # Measured (worst extrapolation view): diffuse 0%, phong 0.13%, global 0% of the
    # surface pixels. Predicted highlights add no bright patches beyond what the per-point
    # models already show.
    assert worst["global"] <= worst["phong"] + 0.002, worst
    assert worst["global"] <= worst["diffuse"] + 0.005, worst


def test_no_highlight_anywhere_means_the_shading_finds_the_light(datasets, tmp_path):
    ds = datasets["diffuse_only"]
    _, info = run(tmp_path, ds, "global")
    # No material is specular, so the per-point (phong) lobes stand: stray peaks on shadow edges
    # only (measured 0.004).
    assert info["materials"] == []
    assert info["lobes_per_leaf_mean"] < 0.01
    # The diffuse shading alone places the one light (scene/shading_light_search.h). Measured at
    # 64 px: 0.28% of its distance off, 0.11 degrees; 0.29% at 128 px.
    assert len(info["lights"]) == 1 and info["lights"][0]["type"] == "point"
    against = json.loads(lumitree("info", tmp_path / "global.lumitree", "--dataset", ds)
                         .stdout)["lights_against_truth"]
    assert against["matched"] == 1 and against["true"] == 1
    assert against["lights"][0]["match"]["relative_position_error"] < 0.02
    timings = json.loads((tmp_path / "global.timings.json").read_text())["global"]
    # One at a time: the light, then a second that does not earn its place; then the joint
    # search's set, the one light against none.
    assert [s["kept"] for s in timings["shading_search"]["steps"]] == [True, False, True]


def test_a_tilted_softbox_is_found_as_an_area_light(datasets, tmp_path):
    """area_light: a 1.2 m x 0.6 m area light tilted towards two glossy spheres. Its highlights
    place it as a point light; the floor's shading, which darkens away from where it faces as
    well as with distance, makes it an area light facing the way it shines."""
    ds = datasets["area_light"]
    _, info = run(tmp_path, ds, "global")
    assert [light["type"] for light in info["lights"]] == ["area"], info["lights"]
    against = json.loads(lumitree("info", tmp_path / "global.lumitree", "--dataset", ds)
                         .stdout)["lights_against_truth"]
    match = against["lights"][0]["match"]
    truth_radius = against["lights"][0]["radius_m"]
    # Measured at 64 px: 2.0% of its distance off, its normal 1.9 degrees off (0.07 m and 1.7
    # degrees at 128 px).
    assert match["estimated_type"] == "area" and against["lights"][0]["type"] == "AREA"
    assert match["relative_position_error"] < 0.04, match
    assert match["normal_error_deg"] < 4.0, match
    timings = json.loads((tmp_path / "global.timings.json").read_text())["global"]["shading"]
    # Measured: the area fit's cost is 0.41 of the point fit's (0.33 at 128 px), against the
    # 0.7 it must reach; a true point light's is at least 0.86 of it.
    assert timings["kept"] and timings["cost_after"] < 0.6 * timings["cost_as_points"], timings
    # The spheres' soft shadows give the softbox's size: measured 0.520 m at 64 px, 8 spp, and
    # 0.519 m at 128 px against the 0.479 m of a disc of its area. The highlights do not agree
    # with it (measured: 3.7% more held-out cost at 128 px), and the model keeps radius 0.
    (penumbra,) = timings["penumbrae"]
    assert penumbra["measured"], penumbra
    assert abs(penumbra["radius_m"] - truth_radius) < 0.25 * truth_radius, penumbra
    # The rectangle they show: measured 1.26 m x 0.73 m at 64 px, 8 spp, its long side 8.2
    # degrees off the softbox's (1.30 m x 0.63 m and 2.6 degrees at 128 px, 16 spp). At 64 px it
    # lowers the square's cost by 2.2%, short of the 3% asked, so it is not reported as measured
    # there (5.4% at 128 px).
    rectangle = penumbra["rectangle"]
    truth = json.loads((ds / "transforms.json").read_text())["lumitree"]["truth"]["lights"][0]
    assert truth["size_m"][0] >= truth["size_m"][1]  # x_axis is the long side's way
    for found, true in zip(rectangle["size_m"], truth["size_m"]):
        assert abs(found - true) < 0.3 * true, (rectangle, truth)
    along = abs(float(np.dot(rectangle["long_axis"], truth["x_axis"])))
    assert along > math.cos(math.radians(15.0)), (rectangle, truth)
    # The model keeps what was measured beside its own radius 0, and `info`, the truth report
    # and the PLY carry it: the disc, and the rectangle only where it counts as measured.
    kept = info["lights"][0]["penumbra"]
    assert kept["radius_m"] == pytest.approx(penumbra["radius_m"]), kept
    assert match["estimated_penumbra_radius_m"] == pytest.approx(penumbra["radius_m"])
    assert ("size_m" in kept) == ("estimated_penumbra_size_m" in match) == rectangle["measured"]
    ply = tmp_path / "global.ply"
    lumitree("export", tmp_path / "global.lumitree", "-o", ply)
    (light,) = read_lumitree_ply(ply).lights()
    assert light.kind == "area"
    np.testing.assert_allclose(light.normal, info["lights"][0]["normal"], atol=1e-6)
    assert light.penumbra_radius == pytest.approx(penumbra["radius_m"], rel=1e-6)
    assert (light.penumbra_rectangle is not None) == rectangle["measured"]


def test_a_spot_is_found_as_a_spot_light_with_its_cone(datasets, tmp_path):
    """spot_light: a 50-degree spot (blend 0.15) hung high to one side. Its highlights place it as
    a point light; the floor it lights, a soft-rimmed ellipse dark beyond, makes it a spot with
    the cone Blender gave it."""
    ds = datasets["spot_light"]
    _, info = run(tmp_path, ds, "global")
    assert [light["type"] for light in info["lights"]] == ["spot"], info["lights"]
    against = json.loads(lumitree("info", tmp_path / "global.lumitree", "--dataset", ds)
                         .stdout)["lights_against_truth"]
    truth = against["lights"][0]
    match = truth["match"]
    # Measured at 64 px, 8 spp: 3.6% of its distance off (along the way to it: the apex and the
    # angle trade against each other over the lit ellipse), its axis 0.46 degrees off, the cone
    # 51.8 degrees against 50 and the blend 0.17 against 0.15 (0.79%, 0.10 degrees, 50.7 and
    # 0.18 at 128 px, 16 spp). The held-out highlights cost 3.3% more with the spot, within the
    # 4% allowed (scene/shading_light_fit.h).
    assert match["estimated_type"] == "spot" and truth["type"] == "SPOT"
    assert match["relative_position_error"] < 0.07, match
    assert match["normal_error_deg"] < 2.0, match
    assert abs(match["estimated_spot_angle_rad"] - truth["spot_angle_rad"]) < 0.1, match
    assert abs(match["estimated_spot_blend"] - truth["spot_blend"]) < 0.1, match
    timings = json.loads((tmp_path / "global.timings.json").read_text())["global"]["shading"]
    # Measured: the spot fit's cost is 0.39 of the point fit's (0.17 at 128 px).
    assert timings["kept"] and timings["cost_after"] < 0.6 * timings["cost_as_points"], timings
    ply = tmp_path / "global.ply"
    lumitree("export", tmp_path / "global.lumitree", "-o", ply)
    (light,) = read_lumitree_ply(ply).lights()
    assert light.kind == "spot"
    np.testing.assert_allclose(light.normal, info["lights"][0]["direction"], atol=1e-6)
    assert light.spot_angle_rad == pytest.approx(info["lights"][0]["spot_angle_rad"], rel=1e-6)


def test_global_storage_grows_by_at_most_12_bytes_over_diffuse(two_lights, datasets, tmp_path):
    _, diffuse = run(tmp_path, datasets["two_lights"], "diffuse")
    grown = two_lights[0]["global"][1]["bytes_per_leaf"] - diffuse["bytes_per_leaf"]
    # 7 bytes a leaf (normal, material, lights) plus the light and material tables.
    assert 6.9 < grown < 12.0, grown


def test_quadtree_axis_normal_fits_as_well_and_raw_refuses_it(datasets, tmp_path):
    ds = datasets["glossy_spheres"]
    scores = {}
    for axis in ("z", "normal"):
        model = tmp_path / f"{axis}.lumitree"
        lumitree("reconstruct", ds, "-o", model, "--method", "phong", "--quadtree-axis", axis)
        lumitree("render", model, "--dataset", ds, "-o", tmp_path / axis, "--no-png")
        lumitree("compare", tmp_path / axis, "--dataset", ds, "--json", tmp_path / f"{axis}.json")
        scores[axis] = json.loads((tmp_path / f"{axis}.json").read_text())["mean"]["highlight_psnr"]
    # Measured at 256 px: 17.25 dB (z) and 17.34 dB (normal); here the two agree within 1 dB.
    assert abs(scores["normal"] - scores["z"]) < 1.0, scores
    proc = lumitree("reconstruct", ds, "-o", tmp_path / "raw.lumitree", "--method", "raw",
                    "--quadtree-axis", "normal", check=False)
    assert proc.returncode != 0 and "--quadtree-axis normal" in proc.stderr
    assert not (tmp_path / "raw.lumitree").exists()


def test_sharp_highlight_at_64_px_the_shading_places_the_mirrors_light(datasets, tmp_path):
    """At 64 px only 3 leaves of the mirror sphere show its highlight to a ring camera: too few
    to place the light. The rays give a point light and a directional light (5 and 4 rays), no
    material turns specular under them, so both are dropped; the rays of the lobes BIC keeps
    give none either. The floor's diffuse shading then places the light
    (scene/shading_light_search.h), and with it the mirror becomes specular and the light is
    refined on its highlight. The 256 px figures are in README.md, "Status"."""
    ds = datasets["sharp_highlight"]
    phong, _ = run(tmp_path, ds, "phong")
    glob, info = run(tmp_path, ds, "global")
    # Measured: phong 31.99 dB, highlights 4.82 dB; global 34.03 dB, highlights 30.70 dB (before
    # the shading's light, global was phong's model: 4.82 dB).
    assert glob["highlight_psnr"] >= phong["highlight_psnr"] + 15.0, (phong, glob)
    assert glob["psnr"] >= phong["psnr"] + 1.0, (phong, glob)
    assert any(m["specular"] for m in info["materials"]), info
    against = json.loads(lumitree("info", tmp_path / "global.lumitree", "--dataset", ds)
                         .stdout)["lights_against_truth"]
    # Measured: 0.8% of its distance off, radius 0.22 m (truth 0.3 m).
    assert against["matched"] == 1 and against["estimated"] == 1, against
    assert against["lights"][0]["match"]["relative_position_error"] < 0.03, against
    timings = json.loads((tmp_path / "global.timings.json").read_text())["global"]
    assert timings["shading_search"]["scene_terms_tried"], timings["shading_search"]


@pytest.fixture(scope="module")
def sharp_128(tmp_path_factory):
    """sharp_highlight at 128 px and 32 spp: the smallest capture where the mirror's highlight
    shows enough leaves to place the light (at 64 px: 3 leaves; at 8 spp Cycles' noise makes
    stray peaks)."""
    path = tmp_path_factory.mktemp("sharp128") / "ds"
    subprocess.run([RENDER_DATASET, os.path.join(ROOT, "example_scenes", "sharp_highlight.py"),
                    "-o", str(path), "--resolution", "128", "--samples", "32"],
                   check=True, capture_output=True, timeout=900)
    return path


def test_sharp_highlight_at_128_px_refines_the_light_on_the_mirror(sharp_128, tmp_path):
    phong, _ = run(tmp_path, sharp_128, "phong")
    glob, info = run(tmp_path, sharp_128, "global")
    timings = json.loads((tmp_path / "global.timings.json").read_text())["global"]
    # The light is refined on the mirror's samples, with a size, and the held-out views keep it
    # (measured: their cost 2.99 -> 2.54).
    kept = [r for r in timings["refinements"] if r["kept"]]
    assert len(kept) == 1 and kept[0]["held_out_after"] < kept[0]["held_out_before"], kept
    assert len(info["lights"]) == 1 and info["lights"][0]["radius_m"] > 0.0, info["lights"]
    _, truth = _truth_lights(sharp_128)
    error = _relative_errors(info["lights"], truth, np.array([0.0, 0.0, 0.7]))[0]
    # Measured: 4.6% of the light's distance (the rays alone: 4.3%; at 256 px 9.4% -> 1.5%),
    # radius 0.23 m (truth 0.3); highlight PSNR phong 5.84 dB, global 9.36 dB.
    assert error < 0.07, error
    assert glob["highlight_psnr"] > phong["highlight_psnr"] + 2.5, (phong, glob)
    assert glob["psnr"] >= phong["psnr"] - 0.1
    # The disc lobes add no bright patches on the extrapolation views. Measured: phong 0.006%,
    # global 0.033% of the surface pixels in the worst view.
    bp = {m: _worst_bright_patch_share(sharp_128, tmp_path, m) for m in ("phong", "global")}
    assert bp["global"] <= bp["phong"] + 0.002, bp


@pytest.mark.parametrize("method", method_names("phong_lobes"))
def test_every_lobe_a_point_has_reaches_the_ply(datasets, tmp_path, method):
    """three_lights: the scene-fit methods predict a lobe per light a point sees, three on the
    sphere's top, and the PLY has a slot for each."""
    ds = datasets["three_lights"]
    model, ply_path = tmp_path / "m.lt", tmp_path / "m.ply"
    lumitree("reconstruct", ds, "-o", model, "--method", method)
    lumitree("export", model, "-o", ply_path)
    info = json.loads(lumitree("info", model).stdout)
    ply = read_lumitree_ply(str(ply_path))
    counts = ply.columns["lobe_count"].astype(int)
    values, freq = np.unique(counts, return_counts=True)
    assert {str(v): int(f) for v, f in zip(values, freq)} == info["lobes_per_leaf_histogram"]
    assert ply.lobe_slots() == max(2, counts.max())
    if method in method_names("scene_fit"):
        # Measured: 303 (auto) and 268 (global) of the sphere's 2551 points have three;
        # the matte floor has none (a lobe that broad stays diffuse, fit/bounds.h).
        assert (counts >= 3).sum() > 150, np.bincount(counts)
    # The scene fit's lights reach the PLY's comments, as `info` gives them.
    lights = ply.lights()
    assert len(lights) == len(info.get("lights", []))
    for got, want in zip(lights, info.get("lights", [])):
        assert got.kind == want["type"]
        np.testing.assert_allclose(got.position, want.get("position", want.get("direction")),
                                   rtol=1e-6)


def test_outdoors_the_sun_is_found_and_auto_is_never_worse(datasets, tmp_path):
    """outdoor_sun_sky: a sun and a blue sky over a rough Principled ground. The ground's
    grazing-angle brightening must not become a light or a material lobe."""
    ds = datasets["outdoor_sun_sky"]
    doc = json.loads((ds / "transforms.json").read_text())
    (sun,) = doc["lumitree"]["truth"]["lights"]
    metrics = {m: run(tmp_path, ds, m) for m in ("diffuse", "phong", "auto", "global")}
    lights = metrics["global"][1]["lights"]
    assert [light["type"] for light in lights] == ["directional"]
    found = np.array(lights[0]["direction"]) / np.linalg.norm(lights[0]["direction"])
    error_deg = np.degrees(np.arccos(np.clip(found @ -np.array(sun["direction"]), -1, 1)))
    # Measured at 64 px: 1.07 deg, refined on the samples (3.8 deg from the rays alone; 0.3 deg
    # at 128 px, README.md, "Status").
    assert error_deg < 2.0, error_deg
    psnr = {m: mean["psnr"] for m, (mean, _) in metrics.items()}
    hl = {m: mean["highlight_psnr"] for m, (mean, _) in metrics.items()}
    # Measured: auto 27.30, phong 27.08, diffuse 27.07 dB; highlight global 21.19, phong 19.25.
    assert psnr["auto"] >= psnr["phong"] and psnr["auto"] >= psnr["diffuse"], psnr
    assert hl["global"] > hl["phong"] + 1.0, hl
