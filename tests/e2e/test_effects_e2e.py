"""The dataset's declared effects choose the reconstruction's terms (native/README.md, "Declared
effects"): undeclared shadows trace no shadow rays, a declared 8-bit sensor makes saturated
samples lower bounds, and a declaration the samples contradict is said and overruled."""
import json
import math
import shutil
import subprocess

import pytest

from e2e_cli import RENDER_DATASET, ROOT, TINY, lumitree


@pytest.fixture(scope="module")
def no_shadows_8bit(tmp_path_factory):
    """glossy_spheres captured with direct highlights and an 8-bit sensor, and no shadows."""
    path = tmp_path_factory.mktemp("effects") / "ds"
    subprocess.run([RENDER_DATASET, f"{ROOT}/example_scenes/glossy_spheres.py", "-o", str(path),
                    *TINY, "--effects", "direct_highlights,sensor_8bit"],
                   check=True, capture_output=True, timeout=900)
    return path


def _reconstruct(ds, tmp_path, method="global"):
    timings = tmp_path / f"{method}.json"
    proc = lumitree("reconstruct", ds, "-o", tmp_path / f"{method}.lt", "--method", method,
                    "--timings", timings)
    return json.loads(timings.read_text()), proc.stderr


def test_declared_effects_choose_the_terms(no_shadows_8bit, tmp_path):
    timings, stderr = _reconstruct(no_shadows_8bit, tmp_path)
    terms = timings["terms"]
    assert terms["declared"] and not terms["shadow_rays"] and terms["clip_level"] == 1.0
    assert "shadows not declared: no shadow rays traced" in stderr
    assert "sensor_8bit: samples at 1 bound the model from below" in stderr
    # The model keeps what was chosen and why, and `info` reports it.
    assert _info_terms(tmp_path / "global.lt") == terms


def _info_terms(model):
    return json.loads(lumitree("info", model).stdout)["terms"]


def test_undeclared_datasets_keep_every_term(datasets, tmp_path):
    ds = tmp_path / "ds"
    shutil.copytree(datasets["glossy_spheres"], ds)
    doc = json.loads((ds / "transforms.json").read_text())
    del doc["lumitree"]["effects"]
    (ds / "transforms.json").write_text(json.dumps(doc))
    timings, stderr = _reconstruct(ds, tmp_path)
    terms = timings["terms"]
    assert not terms["declared"] and terms["shadow_rays"] and terms["clip_level"] is None
    assert "no effects declared: shadow rays traced" in stderr
    assert _info_terms(tmp_path / "global.lt") == terms


def test_a_contradicted_declaration_is_said_and_the_samples_win(datasets, tmp_path):
    """glossy_spheres has highlights above 1; declaring an 8-bit sensor there is wrong."""
    ds = tmp_path / "ds"
    shutil.copytree(datasets["glossy_spheres"], ds)
    doc = json.loads((ds / "transforms.json").read_text())
    # Ten unknown effects, one with a newline and one too long to print: the notes stay one
    # line each and within what a model may store.
    unknown = ["warp_drive", "two\nlines", "x" * 300] + [f"effect_{k}" for k in range(7)]
    doc["lumitree"]["effects"]["simulated"] += ["sensor_8bit", *unknown]
    (ds / "transforms.json").write_text(json.dumps(doc))
    timings, stderr = _reconstruct(ds, tmp_path, "phong")
    assert timings["terms"]["clip_level"] is None
    assert "sensor_8bit is declared, but" in stderr and "samples exceed 1" in stderr
    assert "unknown effect warp_drive ignored" in stderr
    notes = _info_terms(tmp_path / "phong.lt")["notes"]
    assert notes == timings["terms"]["notes"]
    assert "unknown effect (a name of 9 bytes) ignored" in notes
    assert "unknown effect (a name of 300 bytes) ignored" in notes
    assert notes[-1] == "and 2 more unknown effects ignored"


def test_a_malformed_effect_is_one_error_naming_the_field(datasets, tmp_path):
    ds = tmp_path / "ds"
    shutil.copytree(datasets["glossy_spheres"], ds)
    doc = json.loads((ds / "transforms.json").read_text())
    doc["lumitree"]["effects"]["simulated"] = ["shadows", 7]
    (ds / "transforms.json").write_text(json.dumps(doc))
    proc = lumitree("reconstruct", ds, "-o", tmp_path / "m.lt", check=False)
    assert proc.returncode == 1 and len(proc.stderr.strip().splitlines()) == 1
    assert "lumitree.effects.simulated[1]: expected a string" in proc.stderr


def test_a_declared_environment_light_fits_a_reflected_environment(datasets, tmp_path):
    """outdoor_sun_sky declares environment_light (its sky): the scene's environment is fitted,
    and each specular material keeps it where its held-out views predict better with it.
    glossy_spheres declares neither it nor glossy_interreflection: no term is fitted."""
    timings, _ = _reconstruct(datasets["outdoor_sun_sky"], tmp_path)
    assert timings["terms"]["environment"]
    fits = timings["global"]["environments"]
    assert fits
    for f in fits:
        assert f["held_out_samples"] > 0
        assert f["kept"] == (f["held_out_after"] < f["held_out_before"]), f
    kept = {f["material"] for f in fits if f["kept"]}
    print(f"environment kept by materials {sorted(kept)} of {[f['material'] for f in fits]}")
    # Measured at 64 px: kept by both specular materials (held-out cost 1.0% and 0.8% lower).
    assert kept
    info = json.loads(lumitree("info", tmp_path / "global.lt").stdout)
    assert {m["index"] for m in info["materials"] if m["environment"]} == kept
    sky = info["environment"]["sh_rgb"]
    print(f"the scene's environment, degree-2 harmonics: {sky}")
    assert info["environment"]["degree"] == 2 and len(sky) == 9 and sky[0] == [0, 0, 0]
    assert all(math.isfinite(c) for rgb in sky for c in rgb)
    # The blue sky above, the brown ground below: its z harmonic is bluest. Measured at 64 px:
    # (0.055, 0.061, 0.128); at 128 px (0.067, 0.063, 0.145).
    assert sky[2][2] > max(sky[2][0], sky[2][1]) > 0
    other = tmp_path / "undeclared"
    other.mkdir()
    timings, stderr = _reconstruct(datasets["glossy_spheres"], other)
    assert not timings["terms"]["environment"] and timings["global"]["environments"] == []
    assert "neither environment_light nor glossy_interreflection declared" in stderr
