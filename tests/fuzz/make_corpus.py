#!/usr/bin/env python3
"""Writes the fuzz targets' seed corpora (tests/fuzz/corpus/): small valid inputs from which the
fuzzer mutates. A tiny analytic dataset (a glossy plane seen by six 8 x 8 cameras) gives the
transforms.json and EXR seeds; reconstructing it with every method gives the model seeds.

    tests/fuzz/make_corpus.py [--lumitree build/bin/lumitree]

The corpus is committed; run this again only when a format changes."""
import argparse
import json
import math
import pathlib
import shutil
import subprocess
import tempfile

import numpy as np
import OpenImageIO as oiio

HERE = pathlib.Path(__file__).resolve().parent
ROOT = HERE.parents[1]
SIZE = 8


def look_at(eye, target):
    """Camera-to-world in Blender camera axes (looking down -Z, +Y up), Z-up world."""
    forward = np.asarray(target, float) - eye
    forward /= np.linalg.norm(forward)
    right = np.cross(forward, [0.0, 0.0, 1.0])
    right /= np.linalg.norm(right)
    up = np.cross(right, forward)
    m = np.eye(4)
    m[:3, 0], m[:3, 1], m[:3, 2], m[:3, 3] = right, up, -forward, eye
    return m


def render_plane(m, fl, light):
    """Colour, alpha, planar depth and normal of the plane z = 0 (|x|, |y| < 0.6 m)."""
    j, i = np.mgrid[0:SIZE, 0:SIZE] + 0.5
    d_cam = np.stack([(i - SIZE / 2) / fl, -(j - SIZE / 2) / fl, -np.ones_like(i)], -1)
    d_world = d_cam @ m[:3, :3].T
    eye = m[:3, 3]
    t = -eye[2] / d_world[..., 2]
    hit = eye + t[..., None] * d_world
    inside = (np.abs(hit[..., 0]) < 0.6) & (np.abs(hit[..., 1]) < 0.6) & (t > 0)
    to_light = light - hit
    to_light /= np.linalg.norm(to_light, axis=-1, keepdims=True)
    to_eye = -d_world / np.linalg.norm(d_world, axis=-1, keepdims=True)
    mirror = to_light * [-1, -1, 1]
    spec = np.clip(np.sum(mirror * to_eye, -1), 0, 1) ** 40
    checker = ((np.floor(hit[..., 0] * 5) + np.floor(hit[..., 1] * 5)) % 2)[..., None]
    rgb = (0.2 + 0.5 * checker) * np.array([0.8, 0.5, 0.3]) + spec[..., None]
    px = np.zeros((SIZE, SIZE, 10), np.float32)
    px[..., :3] = np.where(inside[..., None], rgb, 0.0)
    px[..., 3] = inside
    px[..., 4] = np.where(inside, t, 1e10)  # planar depth: d_cam has z = -1
    px[..., 7:10] = np.where(inside[..., None], [0.0, 0.0, 1.0], 0.0)
    return px


CHANNELS = ["ViewLayer.Combined.R", "ViewLayer.Combined.G", "ViewLayer.Combined.B",
            "ViewLayer.Combined.A", "ViewLayer.Depth.Z", "ViewLayer.GlossDir.R",
            "ViewLayer.GlossDir.G", "ViewLayer.Normal.X", "ViewLayer.Normal.Y",
            "ViewLayer.Normal.Z"]


def write_exr(path, px, half=False):
    spec = oiio.ImageSpec(SIZE, SIZE, px.shape[-1], "half" if half else "float")
    spec.channelnames = CHANNELS[:px.shape[-1]]
    spec.attribute("compression", "zip")
    out = oiio.ImageOutput.create(str(path))
    out.open(str(path), spec)
    out.write_image(px)
    out.close()


def write_dataset(folder):
    fl = SIZE * 1.2
    light = np.array([0.3, -0.2, 1.5])
    frames = []
    (folder / "train").mkdir(parents=True)
    (folder / "test").mkdir()
    for k in range(6):
        a = 2 * math.pi * k / 6
        eye = np.array([1.2 * math.cos(a), 1.2 * math.sin(a), 1.1])
        m = look_at(eye, [0.0, 0.0, 0.0])
        split = "test" if k == 5 else "train"
        name = f"{split}/{k:03d}"
        write_exr(folder / f"{name}.exr", render_plane(m, fl, light))
        frames.append({"file_path": f"{name}.exr", "split": split, "kind": "ring",
                       "transform_matrix": m.tolist()})
    doc = {"w": SIZE, "h": SIZE, "fl_x": fl, "fl_y": fl, "cx": SIZE / 2, "cy": SIZE / 2,
           "camera_angle_x": 2 * math.atan(SIZE / (2 * fl)), "frames": frames,
           "lumitree": {"format_version": 1, "alpha_threshold": 0.5,
                        "depth": {"semantics": "planar", "unit": "m",
                                  "background_sentinel": 1e10},
                        "effects": {"shadows": False}}}
    (folder / "transforms.json").write_text(json.dumps(doc, indent=1))
    return doc


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--lumitree", default=str(ROOT / "build" / "bin" / "lumitree"))
    args = parser.parse_args()
    corpus = HERE / "corpus"
    for target in ("dataset", "model", "exr", "partition", "part"):
        shutil.rmtree(corpus / target, ignore_errors=True)
        (corpus / target).mkdir(parents=True)
    with tempfile.TemporaryDirectory() as tmp:
        ds = pathlib.Path(tmp) / "ds"
        doc = write_dataset(ds)
        shutil.copy(ds / "transforms.json", corpus / "dataset" / "plane.json")
        doc["frames"][1].update(w=SIZE, h=SIZE, fl_x=SIZE * 1.1, cx=3.5)  # per-frame intrinsics
        del doc["lumitree"]["depth"]
        (corpus / "dataset" / "per_frame.json").write_text(json.dumps(doc))
        shutil.copy(ds / "train" / "000.exr", corpus / "exr" / "view.exr")
        write_exr(corpus / "exr" / "half_no_normal.exr",
                  render_plane(np.array(doc["frames"][2]["transform_matrix"]), SIZE * 1.2,
                               np.array([0.3, -0.2, 1.5]))[..., :5], half=True)
        listing = json.loads(subprocess.run([args.lumitree, "methods", "--json"], check=True,
                                            capture_output=True, text=True).stdout)
        for method in (m["name"] for m in listing["methods"]):
            subprocess.run([args.lumitree, "-q", "reconstruct", str(ds), "-o",
                            str(corpus / "model" / f"{method}.lt"), "--method", method],
                           check=True)
        plan = corpus / "partition" / "two_parts.json"
        subprocess.run([args.lumitree, "-q", "dataset", "partition", str(ds), "--parts", "2",
                        "-o", str(plan)], check=True)
        # A plan that names its parts' samples files (kept in tmp: the reader takes only text).
        named = pathlib.Path(tmp) / "with_samples.json"
        subprocess.run([args.lumitree, "-q", "dataset", "partition", str(ds), "--parts", "2",
                        "-o", str(named), "--part-samples"], check=True)
        shutil.copy(named, corpus / "partition" / "with_samples.json")
        for method in ("diffuse", "phong"):
            subprocess.run([args.lumitree, "-q", "reconstruct", str(ds), "-o",
                            str(corpus / "part" / f"{method}.1.part"), "--method", method,
                            "--partition", str(plan), "--part", "1"], check=True)
    for f in sorted(corpus.rglob("*")):
        if f.is_file():
            print(f"{f.relative_to(HERE)}: {f.stat().st_size} bytes")


if __name__ == "__main__":
    main()
