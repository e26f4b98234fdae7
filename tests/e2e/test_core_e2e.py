"""Dataset -> lumitree reconstruct/render/compare/export/info, on datasets made by the add-on."""
import json
import os
import shutil
import struct
import subprocess

import numpy as np
import OpenImageIO as oiio
import pytest

from e2e_cli import LUMITREE, lumitree


def metrics(tmp_path, dataset, method, split, name):
    model = tmp_path / f"{name}.lumitree"
    lumitree("reconstruct", dataset, "-o", model, "--method", method)
    lumitree("render", model, "--dataset", dataset, "--split", split, "-o", tmp_path / name)
    lumitree("compare", tmp_path / name, "--dataset", dataset, "--split", split,
             "--json", tmp_path / f"{name}.json")
    return json.loads((tmp_path / f"{name}.json").read_text()), model


def test_raw_model_rerenders_the_train_views(datasets, tmp_path):
    doc, model = metrics(tmp_path, datasets["glossy_spheres"], "raw", "train", "raw_train")
    assert len(doc["views"]) == 64
    # Measured at 64 px / 8 spp with square splats: mean PSNR 25.1 dB, SSIM 0.90, Yee 1.9%; the
    # surfels (native/README.md, "Geometry") raise the PSNR, which test_geometry_e2e.py bounds.
    # Bounds leave ~1 dB margin.
    assert doc["mean"]["psnr"] > 24.0
    assert doc["mean"]["ssim"] > 0.88
    assert doc["mean"]["yee_fail_fraction"] < 0.03
    for v in doc["views"]:
        assert all(np.isfinite(v[k]) for k in ("psnr", "ssim", "yee_fail_fraction"))
    # Rendered views exist as linear EXR and sRGB PNG.
    assert (tmp_path / "raw_train" / "train" / "000.exr").is_file()
    assert (tmp_path / "raw_train" / "train" / "000.png").is_file()


def test_diffuse_model_reproduces_a_diffuse_scene(datasets, tmp_path):
    doc, model = metrics(tmp_path, datasets["diffuse_only"], "diffuse", "test", "diffuse_test")
    # Measured: test-view PSNR 25.5 dB, SSIM 0.875 (raw: 25.3 / 0.870), i.e. the 24-byte diffuse
    # leaf loses nothing against the full quadtree on a scene without view dependence.
    assert doc["mean"]["psnr"] > 24.5
    assert doc["mean"]["ssim"] > 0.85
    raw, _ = metrics(tmp_path, datasets["diffuse_only"], "raw", "test", "raw_test")
    assert doc["mean"]["psnr"] > raw["mean"]["psnr"] - 0.5
    kinds = {v["kind"] for v in doc["views"]}
    assert kinds == {"interpolation", "extrapolation"}
    assert set(doc["mean_by_kind"]) == kinds


def test_info_and_export(datasets, tmp_path):
    ds = datasets["glossy_spheres"]
    lumitree("reconstruct", ds, "-o", tmp_path / "raw.lt", "--method", "raw")
    lumitree("reconstruct", ds, "-o", tmp_path / "diffuse.lt", "--method", "diffuse")
    raw = json.loads(lumitree("info", tmp_path / "raw.lt").stdout)
    diffuse = json.loads(lumitree("info", tmp_path / "diffuse.lt").stdout)
    for key in ("leaves", "samples", "method", "lobes_per_leaf_mean", "bytes_per_leaf",
                "compression_vs_raw"):
        assert key in raw and key in diffuse
    assert raw["leaves"] == diffuse["leaves"] and raw["samples"] == diffuse["samples"]
    # The raw model is the reference, except for its colour terms (12 bytes each).
    assert raw["bytes_total"] == raw["raw_bytes_total"] + 12 * raw["leaves_with_colour_term"]
    # 24 bytes per leaf, a 9-byte surfel and a bit, 12 bytes per colour term, the fixed header.
    assert diffuse["surfel_bytes_per_leaf"] == pytest.approx(
        9 + 1 / 8 + 12 * diffuse["leaves_with_colour_term"] / diffuse["leaves"], abs=1e-3)
    assert diffuse["bytes_per_leaf"] < 24.1 + diffuse["surfel_bytes_per_leaf"]
    assert diffuse["compression_vs_raw"] > 5
    assert os.path.getsize(tmp_path / "diffuse.lt") == diffuse["bytes_total"]

    lumitree("export", tmp_path / "diffuse.lt", "-o", tmp_path / "points.ply")
    data = (tmp_path / "points.ply").read_bytes()
    header, body = data.split(b"end_header\n", 1)
    lines = header.decode().splitlines()
    assert lines[:2] == ["ply", "format binary_little_endian 1.0"]
    assert f"element vertex {diffuse['leaves']}" in lines
    props = [line.split()[-1] for line in lines if line.startswith("property")]
    assert props == ["x", "y", "z", "red", "green", "blue", "nx", "ny", "nz", "radius", "bg_r",
                     "bg_g", "bg_b"]
    row = 3 * 4 + 3 + 7 * 4
    assert len(body) == row * diffuse["leaves"]
    x, y, z = struct.unpack_from("<3f", body, 0)
    assert all(np.isfinite((x, y, z)))


def loaded_objects(*args):
    """The shared objects the dynamic loader opens for one lumitree command (LD_DEBUG=files)."""
    proc = subprocess.run([LUMITREE, "-q", *map(str, args)], capture_output=True, text=True,
                          timeout=600, env={**os.environ, "LD_DEBUG": "files"})
    assert proc.returncode == 0, proc.stderr
    return [line.split("file=", 1)[1].split()[0] for line in proc.stderr.splitlines()
            if "file=" in line]


def test_openimageio_is_loaded_only_for_yee(datasets, tmp_path):
    # Debian's OpenImageIO brings some 260 libraries, whose loading cost every command 0.45 s
    # (native/README.md, "Libraries"): the commands that compute no Yee metric never load it.
    # PNGs are written with libpng.
    ds = datasets["diffuse_only"]
    model = tmp_path / "m.lt"
    quiet = [("reconstruct", ds, "-o", model, "--method", "diffuse"), ("info", model),
             ("export", model, "-o", tmp_path / "p.ply"),
             ("render", model, "--dataset", ds, "--frame", "64", "--no-png", "-o", tmp_path / "r"),
             ("render", model, "--dataset", ds, "--split", "test", "-o", tmp_path / "r2")]
    for args in quiet:
        objects = loaded_objects(*args)
        assert objects, "LD_DEBUG listed nothing"
        assert not any("OpenImageIO" in o or "liblumitree_oiio" in o for o in objects), args
    assert any("libpng" in o for o in objects)
    png = tmp_path / "r2" / "test" / "000.png"
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    # Yee's metric loads the module, and OpenImageIO with it.
    objects = loaded_objects("compare", tmp_path / "r2", "--dataset", ds)
    assert any("liblumitree_oiio" in o for o in objects)
    assert any("libOpenImageIO.so" in o for o in objects)


def test_lumitree_restarts_once_with_huge_pages_unless_told_otherwise():
    # native/README.md, "Heap": the program re-executes itself once with glibc.malloc.hugetlb=1
    # in GLIBC_TUNABLES; the dynamic loader then starts libc a second time in the same process.
    def libc_starts(tunables):
        env = {k: v for k, v in os.environ.items() if k != "GLIBC_TUNABLES"}
        env["LD_DEBUG"] = "files"
        if tunables is not None:
            env["GLIBC_TUNABLES"] = tunables
        proc = subprocess.run([LUMITREE, "--help"], capture_output=True, text=True, env=env,
                              timeout=60)
        assert proc.returncode == 0, proc.stderr
        return sum(1 for line in proc.stderr.splitlines()
                   if "calling init:" in line and "libc.so.6" in line)
    assert libc_starts(None) == 2
    assert libc_starts("glibc.malloc.check=0") == 2  # another tunable is kept beside it
    assert libc_starts("glibc.malloc.hugetlb=0") == 1  # set either way: no restart
    assert libc_starts("glibc.malloc.hugetlb=1") == 1


def test_output_does_not_depend_on_thread_count(datasets, tmp_path):
    ds = datasets["glossy_spheres"]
    lumitree("reconstruct", ds, "-o", tmp_path / "t1.lt", "--method", "raw", "--threads", "1")
    lumitree("reconstruct", ds, "-o", tmp_path / "t3.lt", "--method", "raw", "--threads", "3")
    assert (tmp_path / "t1.lt").read_bytes() == (tmp_path / "t3.lt").read_bytes()
    lumitree("render", tmp_path / "t1.lt", "--dataset", ds, "--frame", "70", "-o", tmp_path / "a",
             "--threads", "1")
    lumitree("render", tmp_path / "t1.lt", "--dataset", ds, "--frame", "70", "-o", tmp_path / "b",
             "--threads", "3")
    # Pixels, not bytes: the EXR header carries a DateTime.
    _, a = read_exr(tmp_path / "a" / "test" / "006.exr")
    _, b = read_exr(tmp_path / "b" / "test" / "006.exr")
    assert a.shape == (64, 64, 4) and np.array_equal(a, b)


# --- bad input: one line naming the file and the field, non-zero exit, no model left ----------

def write_exr(path, channels, pixels):
    spec = oiio.ImageSpec(pixels.shape[1], pixels.shape[0], len(channels), "float")
    spec.channelnames = channels
    out = oiio.ImageOutput.create(str(path))
    out.open(str(path), spec)
    out.write_image(np.ascontiguousarray(pixels, dtype=np.float32))
    out.close()


def read_exr(path):
    inp = oiio.ImageInput.open(str(path))
    spec = inp.spec()
    px = inp.read_image("float")
    inp.close()
    return list(spec.channelnames), px


def corrupt_truncate(ds):
    f = ds / "train" / "003.exr"
    f.write_bytes(f.read_bytes()[:2000])
    return "train/003.exr"


def corrupt_garbage(ds):
    (ds / "train" / "004.exr").write_bytes(b"not an exr at all" * 10)
    return "train/004.exr"


def corrupt_missing_file(ds):
    (ds / "train" / "005.exr").unlink()
    return "train/005.exr"


def drop_channel(suffix):
    def corrupt(ds):
        f = ds / "train" / "006.exr"
        names, px = read_exr(f)
        keep = [i for i, n in enumerate(names) if not n.endswith(suffix)]
        write_exr(f, [names[i] for i in keep], px[:, :, keep])
        return suffix
    return corrupt


def corrupt_size(ds):
    doc = json.loads((ds / "transforms.json").read_text())
    doc["w"] = doc["w"] + 1
    (ds / "transforms.json").write_text(json.dumps(doc))
    return "disagrees with transforms.json"


def corrupt_nan_matrix(ds):
    doc = json.loads((ds / "transforms.json").read_text())
    doc["frames"][2]["transform_matrix"][1][3] = float("nan")  # json writes NaN
    (ds / "transforms.json").write_text(json.dumps(doc))
    return "transforms.json"


def corrupt_null_matrix(ds):
    doc = json.loads((ds / "transforms.json").read_text())
    doc["frames"][2]["transform_matrix"][1][3] = None
    (ds / "transforms.json").write_text(json.dumps(doc))
    return "frames[2].transform_matrix[1][3]"


def corrupt_nan_pixel(ds):
    f = ds / "train" / "007.exr"
    names, px = read_exr(f)
    px[10, 20, names.index("ViewLayer.Combined.G")] = np.nan
    write_exr(f, names, px)
    return "NaN at pixel (20, 10)"


def corrupt_version(ds):
    doc = json.loads((ds / "transforms.json").read_text())
    doc["lumitree"]["format_version"] = 42
    (ds / "transforms.json").write_text(json.dumps(doc))
    return "lumitree.format_version"


def corrupt_no_train(ds):
    doc = json.loads((ds / "transforms.json").read_text())
    doc["frames"] = [f for f in doc["frames"] if f["split"] == "test"]
    (ds / "transforms.json").write_text(json.dumps(doc))
    return "no train views"


def corrupt_no_transforms(ds):
    (ds / "transforms.json").unlink()
    return "transforms.json"


BAD = {
    "truncated_exr": corrupt_truncate,
    "corrupt_exr": corrupt_garbage,
    "missing_exr": corrupt_missing_file,
    "missing_depth": drop_channel("Depth.Z"),
    "missing_alpha": drop_channel("Combined.A"),
    "size_mismatch": corrupt_size,
    "nan_in_matrix": corrupt_nan_matrix,
    "null_in_matrix": corrupt_null_matrix,
    "nan_in_pixel": corrupt_nan_pixel,
    "unknown_version": corrupt_version,
    "no_train_views": corrupt_no_train,
    "missing_transforms": corrupt_no_transforms,
}


@pytest.mark.parametrize("case", sorted(BAD))
def test_bad_input_fails_with_one_line_and_no_model(datasets, tmp_path, case):
    ds = tmp_path / "ds"
    shutil.copytree(datasets["glossy_spheres"], ds)
    needle = BAD[case](ds)
    out = tmp_path / "out"
    out.mkdir()
    proc = lumitree("reconstruct", ds, "-o", out / "model.lumitree", check=False)
    assert proc.returncode != 0
    lines = [line for line in proc.stderr.splitlines() if line.strip()]
    assert len(lines) == 1, proc.stderr
    assert lines[0].startswith("lumitree: error: ")
    assert needle in lines[0], lines[0]
    assert os.listdir(out) == []  # no model, no temporary file


def test_bad_model_files_are_refused(tmp_path):
    (tmp_path / "x.lumitree").write_bytes(b"LUMITREE" + b"\0" * 10)
    for cmd in (["info"], ["export"]):
        args = cmd + [tmp_path / "x.lumitree"]
        if cmd == ["export"]:
            args += ["-o", tmp_path / "x.ply"]
        proc = lumitree(*args, check=False)
        assert proc.returncode != 0 and "x.lumitree" in proc.stderr
    assert not (tmp_path / "x.ply").exists()
    proc = lumitree("info", tmp_path / "absent.lumitree", check=False)
    assert proc.returncode != 0 and "absent.lumitree" in proc.stderr
