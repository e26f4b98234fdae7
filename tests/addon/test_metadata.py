import copy
import json

import pytest

from lumitree.core import effects, metadata
from lumitree.core.intrinsics import intrinsics_from_blender
from lumitree.core.rings import RingSettings, ring_poses, held_out_poses


def make_doc():
    s = RingSettings(rings=2, per_ring=3, test_views=2)
    poses = ring_poses(s, (0, 0, 0), 5.0) + held_out_poses(s, (0, 0, 0), 5.0)
    frames = [metadata.frame_entry(i, p, f"{p.split}/{i:03d}.exr") for i, p in enumerate(poses)]
    intr = intrinsics_from_blender(50, 36, 36, "AUTO", 32, 32)
    return metadata.build_transforms(
        intr, frames, blender_version="3.4.1", engine="CYCLES", samples=8,
        effects=effects.normalise_effects(["shadows"]),
        light_paths=effects.light_paths_for(["shadows"]).as_dict(), render_bias={},
        truth={"lights": [], "materials": {}}, ring={}, channels={"depth": "Depth.Z"})


def test_built_document_is_valid_and_json_serialisable():
    doc = make_doc()
    assert metadata.validate_transforms(doc) == []
    again = json.loads(json.dumps(doc))
    assert metadata.validate_transforms(again) == []
    # nerfstudio's keys are present with their meaning
    for key in ("w", "h", "fl_x", "fl_y", "cx", "cy", "camera_angle_x"):
        assert key in doc
    assert all("file_path" in f and "transform_matrix" in f for f in doc["frames"])
    assert doc["lumitree"]["depth"]["semantics"] == "planar"


@pytest.mark.parametrize("mutate, field", [
    (lambda d: d.pop("fl_x"), "fl_x"),
    (lambda d: d.__setitem__("w", 0), "w"),
    (lambda d: d["frames"][0]["transform_matrix"][1].__setitem__(2, float("nan")),
     "frames[0].transform_matrix"),
    (lambda d: d["lumitree"].__setitem__("format_version", 99), "lumitree.format_version"),
    (lambda d: d["frames"][1].__setitem__("split", "val"), "frames[1].split"),
    (lambda d: d.__setitem__("frames", [f for f in d["frames"] if f["split"] == "test"]),
     "frames"),
])
def test_each_schema_problem_names_its_field(mutate, field):
    doc = copy.deepcopy(make_doc())
    mutate(doc)
    errors = metadata.validate_transforms(doc)
    assert errors and any(e.startswith(field) for e in errors), errors


def test_a_shard_may_hold_only_held_out_views():
    doc = make_doc()
    doc["frames"] = [f for f in doc["frames"] if f["split"] == "test"]
    assert metadata.validate_transforms(doc) != []
    doc["lumitree"]["shard"] = {"index": 2, "count": 4, "views": 8}
    assert metadata.validate_transforms(doc) == []


def test_effects_decide_light_paths():
    direct = effects.light_paths_for([])
    assert direct.max_bounces == 0 and not direct.cast_shadows
    assert not direct.caustics_reflective
    shadows = effects.light_paths_for(["shadows"])
    assert shadows.cast_shadows and shadows.glossy_bounces == 0
    glossy = effects.light_paths_for(["glossy_interreflection", "caustics"])
    assert glossy.glossy_bounces > 0 and glossy.max_bounces >= glossy.glossy_bounces
    assert glossy.caustics_reflective and glossy.diffuse_bounces == 0
    assert effects.normalise_effects(["shadows", "shadows", " "]) == \
        ["direct_highlights", "shadows"]
    with pytest.raises(ValueError, match="unknown effect"):
        effects.normalise_effects(["lens_flare"])


def test_sensor_8bit_clips_and_quantises_on_the_srgb_grid():
    import numpy as np

    v = effects.quantise_8bit_srgb(np.array([-1.0, 0.0, 0.18, 0.5, 1.0, 7.0, np.nan]))
    assert v[0] == 0.0 and v[1] == 0.0 and v[-1] == 0.0
    assert v[4] == pytest.approx(1.0) and v[5] == pytest.approx(1.0)  # clipped: a plateau
    # Every output is an 8-bit sRGB code value decoded to linear.
    encoded = np.where(v <= 0.0031308, 12.92 * v, 1.055 * np.power(v, 1 / 2.4) - 0.055)
    assert np.allclose(encoded * 255, np.round(encoded * 255), atol=1e-6)
    # Quantisation error is at most half a code step (in sRGB).
    x = np.linspace(0, 1, 1001)
    q = effects.quantise_8bit_srgb(x)

    def enc(a):
        return np.where(a <= 0.0031308, 12.92 * a, 1.055 * np.power(a, 1 / 2.4) - 0.055)

    assert np.max(np.abs(enc(q) - enc(x))) <= 0.5 / 255 + 1e-9
    assert "sensor_8bit" in effects.normalise_effects(["sensor_8bit"])


def test_cycles_time_from_an_exr_header(tmp_path):
    from lumitree.core.exr_header import cycles_total_seconds

    # The attribute as OpenEXR stores it: name, type, int32 size, value.
    value = b"01:02.50"
    head = (b"\x76\x2f\x31\x01" + b"cycles.ViewLayer.total_time\x00string\x00" +
            len(value).to_bytes(4, "little") + value)
    (tmp_path / "a.exr").write_bytes(head)
    assert cycles_total_seconds(str(tmp_path / "a.exr")) == pytest.approx(62.5)
    (tmp_path / "b.exr").write_bytes(b"\x76\x2f\x31\x01 no attribute")
    assert cycles_total_seconds(str(tmp_path / "b.exr")) == 0.0
    assert cycles_total_seconds(str(tmp_path / "missing.exr")) == 0.0
