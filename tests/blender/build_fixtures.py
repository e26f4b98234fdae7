"""Builds the inputs of the headless Blender tests on the host, once per `tools/test` run:
a tiny glossy_spheres dataset (64 px, 8 samples), its phong model, the PLY export, the test-view
renders and `lumitree compare`'s metrics, the PLY of its global model, and the PLY of a global
model of three_lights. The Blender 4.3 tier
runs in a Debian 13 root where build/bin/lumitree (linked against Debian 12's libraries) cannot
run, so both tiers read these.

    /usr/bin/python3 tests/blender/build_fixtures.py OUTDIR
"""
import os
import shutil
import subprocess
import sys

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", ".."))
LUMITREE = os.path.join(ROOT, "build", "bin", "lumitree")


def run(*argv):
    proc = subprocess.run(list(map(str, argv)), capture_output=True, text=True, timeout=900)
    if proc.returncode != 0:
        sys.exit(f"build_fixtures: {' '.join(map(str, argv))} failed:\n{proc.stderr[-2000:]}")


def capture(scene, dataset):
    """A tiny dataset (64 px, 8 samples) of example_scenes/SCENE.py."""
    run(os.path.join(ROOT, "tools", "render-dataset"),
        os.path.join(ROOT, "example_scenes", f"{scene}.py"), "-o", dataset,
        "--resolution", "64", "--samples", "8")


def model_and_ply(dataset, model, ply, method):
    run(LUMITREE, "-q", "reconstruct", dataset, "-o", model, "--method", method)
    run(LUMITREE, "-q", "export", model, "-o", ply)


def main():
    out = os.path.abspath(sys.argv[1])
    partial = out + ".partial"
    shutil.rmtree(partial, ignore_errors=True)
    os.makedirs(partial)
    dataset = os.path.join(partial, "dataset")
    capture("glossy_spheres", dataset)
    # Model and renders keep their final paths' names: the tests find them relative to `out`.
    model_and_ply(dataset, os.path.join(partial, "model.lumitree"),
                  os.path.join(partial, "model.ply"), "phong")
    # The global model too: its PLY adds normal_x/y/z and material to the lobe columns.
    model_and_ply(dataset, os.path.join(partial, "global.lumitree"),
                  os.path.join(partial, "global.ply"), "global")
    # Three lights: global predicts a lobe per light it sees, more than two slots' worth.
    three = os.path.join(partial, "three_lights")
    capture("three_lights", three)
    model_and_ply(three, os.path.join(partial, "three.lumitree"),
                  os.path.join(partial, "three_lights.ply"), "global")
    run(LUMITREE, "-q", "render", os.path.join(partial, "model.lumitree"), "--dataset", dataset,
        "--split", "test", "-o", os.path.join(partial, "render"), "--no-png")
    run(LUMITREE, "-q", "compare", os.path.join(partial, "render"), "--dataset", dataset,
        "--json", os.path.join(partial, "metrics.json"))
    shutil.rmtree(out, ignore_errors=True)
    os.rename(partial, out)
    print(f"build_fixtures: {out}")


if __name__ == "__main__":
    main()
