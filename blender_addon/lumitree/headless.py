"""Headless capture: `blender -b [scene.blend] --python headless.py -- SCENE -o DATASET [flags]`.

`tools/render-dataset` builds that command line. Exit status 0 on success; on an expected failure
one line `render-dataset: error: ...` on stderr and exit status 2.
"""

from __future__ import annotations

import argparse
import os
import runpy
import sys
import time

import bpy

# Run as a script (not imported as the add-on): make the package importable from the checkout.
sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))

from lumitree.capture import CaptureError, CaptureSettings, capture_steps  # noqa: E402
from lumitree.core.rings import RingSettings  # noqa: E402


def _parse(argv):
    p = argparse.ArgumentParser(prog="render-dataset",
                                description="Render a lumitree ring dataset with Cycles.")
    p.add_argument("scene", help="a .blend file or a Python scene script")
    p.add_argument("-o", "--output", required=True, help="dataset folder to write")
    p.add_argument("--rings", type=int, default=8, help="elevation rings (default 8)")
    p.add_argument("--per-ring", type=int, default=8, help="cameras per ring (default 8)")
    p.add_argument("--elevation-min", type=float, default=10.0, help="lowest ring, degrees")
    p.add_argument("--elevation-max", type=float, default=70.0, help="highest ring, degrees")
    p.add_argument("--stagger", type=float, default=None,
                   help="azimuth offset per ring, degrees (default half a camera step)")
    p.add_argument("--resolution", type=int, default=256, help="image edge, pixels (default 256)")
    p.add_argument("--samples", type=int, default=64, help="Cycles samples per pixel (default 64)")
    p.add_argument("--test-views", type=int, default=8, help="held-out views (default 8)")
    p.add_argument("--radius", type=float, default=None,
                   help="camera distance from the target, metres (default: from the bounds)")
    p.add_argument("--target", default=None,
                   help="X,Y,Z the cameras aim at, metres (default: centre of the bounds)")
    p.add_argument("--effects", default=None,
                   help="comma-separated effects to simulate (default: what the scene declares)")
    p.add_argument("--overwrite", action="store_true", help="replace an existing dataset")
    p.add_argument("--shard", default="1/1", metavar="I/N",
                   help="render only share I of N (1-based; views n with n %% N == I - 1) into a "
                        "dataset shard; `lumitree dataset merge` joins the N shards "
                        "(default 1/1: every view)")
    return p.parse_args(argv)


def _parse_shard(text: str):
    try:
        index, count = (int(v) for v in text.split("/"))
        return index, count
    except ValueError:
        _fail(f"--shard: expected I/N, two whole numbers (got {text!r})")


def _fail(message: str):
    sys.stderr.write(f"render-dataset: error: {message}\n")
    sys.stderr.flush()
    # os._exit: Blender turns SystemExit from a --python script into its own exit handling, which
    # may print a traceback; the user gets exactly one line instead.
    os._exit(2)


def _load_scene_script(path: str):
    """Runs a scene script in a scene emptied of the factory-startup objects. A script declares its
    effects with a module-level EFFECTS list of names."""
    for obj in list(bpy.data.objects):
        bpy.data.objects.remove(obj)
    for block in (bpy.data.meshes, bpy.data.lights, bpy.data.cameras, bpy.data.materials):
        for item in list(block):
            if item.users == 0:
                block.remove(item)
    namespace = runpy.run_path(path, run_name="__lumitree_scene__")
    effects = namespace.get("EFFECTS")
    if effects is not None:
        bpy.context.scene["lumitree_effects"] = ",".join(effects)


def main(argv):
    args = _parse(argv)
    if not os.path.isfile(args.scene):
        _fail(f"{args.scene}: scene file not found")
    if args.scene.endswith(".py"):
        try:
            _load_scene_script(args.scene)
        except Exception as e:  # a user's script: report its error in one line
            _fail(f"{args.scene}: scene script failed: {type(e).__name__}: {e}")
    target = None
    if args.target:
        try:
            target = tuple(float(v) for v in args.target.split(","))
            assert len(target) == 3
        except (ValueError, AssertionError):
            _fail(f"--target: expected X,Y,Z in metres (got {args.target!r})")
    settings = CaptureSettings(
        ring=RingSettings(args.rings, args.per_ring, args.elevation_min, args.elevation_max,
                          args.stagger, args.test_views),
        resolution=args.resolution, samples=args.samples, radius_m=args.radius, target=target,
        effects=args.effects.split(",") if args.effects is not None else None,
        overwrite=args.overwrite, shard=_parse_shard(args.shard))
    t0 = time.perf_counter()
    try:
        for done, total, message in capture_steps(bpy.context.scene, args.output, settings):
            print(f"[{done}/{total}] {message}", flush=True)
    except (CaptureError, ValueError) as e:
        _fail(str(e))
    print(f"render-dataset: wrote {os.path.abspath(args.output)} "
          f"({time.perf_counter() - t0:.1f} s)", flush=True)


if __name__ == "__main__":
    argv = sys.argv[sys.argv.index("--") + 1:] if "--" in sys.argv else []
    main(argv)
