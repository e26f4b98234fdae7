"""Every method's geometry: models give back what the cameras saw (their own train views), the
surfels reach the PLY under the names other point-cloud tools read, and textures keep their
edges (native/README.md, "Geometry")."""
import json

import numpy as np
import pytest

from e2e_cli import lumitree


def _mean_psnr(tmp_path, dataset, method, split):
    model = tmp_path / f"{method}.lt"
    if not model.exists():
        lumitree("reconstruct", dataset, "-o", model, "--method", method)
    out = tmp_path / f"{method}_{split}"
    lumitree("render", model, "--dataset", dataset, "--split", split, "-o", out, "--no-png")
    lumitree("compare", out, "--dataset", dataset, "--split", split, "--json", f"{out}.json")
    return json.loads(open(f"{out}.json").read())["mean"]["psnr"]


@pytest.mark.parametrize("method", ["raw", "diffuse"])
def test_a_model_gives_back_its_own_train_views(datasets, tmp_path, method):
    psnr = _mean_psnr(tmp_path, datasets["diffuse_only"], method, "train")
    print(f"diffuse_only {method}: train views {psnr:.2f} dB")
    # Measured at 64 px, 8 spp: raw 32.8 dB, diffuse 31.9 dB (square splats at the leaf
    # positions gave 26.4 and 26.1 dB). Bounds leave about 1 dB.
    assert psnr > {"raw": 31.7, "diffuse": 30.4}[method]


def test_textured_glossy_auto_beats_the_per_point_and_diffuse_models(datasets, tmp_path):
    ds = datasets["textured_glossy"]
    psnr = {m: _mean_psnr(tmp_path, ds, m, "test") for m in ("diffuse", "phong", "auto")}
    print(f"textured_glossy test views: {psnr}")
    # Measured at 64 px, 8 spp: diffuse 28.42, phong 28.18, auto 28.50 dB.
    assert psnr["auto"] >= psnr["diffuse"] and psnr["auto"] >= psnr["phong"]


def test_the_ply_opens_in_open3d_with_points_colours_and_normals(datasets, tmp_path):
    import open3d as o3d  # Debian's python3-open3d, which tools/setup installs
    model, ply = tmp_path / "m.lt", tmp_path / "m.ply"
    lumitree("reconstruct", datasets["glossy_spheres"], "-o", model, "--method", "auto")
    lumitree("export", model, "-o", ply)
    info = json.loads(lumitree("info", model).stdout)
    cloud = o3d.io.read_point_cloud(str(ply))
    assert len(cloud.points) == info["leaves"]
    assert cloud.has_colors() and cloud.has_normals()
    normals = np.asarray(cloud.normals)
    np.testing.assert_allclose(np.linalg.norm(normals, axis=1), 1.0, atol=1e-4)
    colours = np.asarray(cloud.colors)
    assert colours.min() >= 0.0 and colours.max() <= 1.0 and colours.std() > 0.01
