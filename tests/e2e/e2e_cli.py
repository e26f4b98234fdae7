"""Running the lumitree executable from the end-to-end tests."""
import hashlib
import json
import os
import shutil
import subprocess
import sys

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", ".."))
# LUMITREE_BIN runs the suite against another build, such as tools/test --sanitize's.
LUMITREE = os.environ.get("LUMITREE_BIN", os.path.join(ROOT, "build", "bin", "lumitree"))
RENDER_DATASET = os.path.join(ROOT, "tools", "render-dataset")
# The add-on's bpy-free PLY reader, the one Blender imports with.
sys.path.insert(0, os.path.join(ROOT, "blender_addon"))
from lumitree.core.ply import read_lumitree_ply  # noqa: E402,F401

# 64 px, 8 samples: the full 8 x 8 ring plus 8 test views renders in a few seconds.
TINY = ["--resolution", "64", "--samples", "8"]


def lumitree(*args, check=True):
    proc = subprocess.run([LUMITREE, "-q", *map(str, args)], capture_output=True, text=True,
                          timeout=600)
    if check and proc.returncode != 0:
        raise AssertionError(f"lumitree {' '.join(map(str, args))} failed: {proc.stderr}")
    return proc


def methods():
    """The build's method registry (`lumitree methods --json`): what the suites run over."""
    return json.loads(lumitree("methods", "--json").stdout)


def method_names(capability=None):
    return [m["name"] for m in methods()["methods"]
            if capability is None or m["capabilities"][capability]]


def digest(folder):
    """SHA-256 of every file under `folder`, by relative path: what "inputs unchanged" means."""
    return {p.relative_to(folder): hashlib.sha256(p.read_bytes()).hexdigest()
            for p in sorted(folder.rglob("*")) if p.is_file()}


def refused(args, root, expect):
    """`lumitree ARGS` fails with one error line holding `expect`, and changes nothing under
    root (no file written, none half-written). Returns the line."""
    before = digest(root)
    proc = lumitree(*args, check=False)
    assert proc.returncode != 0
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1, proc.stderr
    assert expect in lines[0], lines[0]
    assert digest(root) == before
    assert not [p for p in root.iterdir() if ".partial-" in p.name]
    return lines[0]


def diffuse_case(dataset, root):
    """A copy of `dataset` under root/ds and its diffuse model root/m.lt, to break things on."""
    ds = root / "ds"
    shutil.copytree(dataset, ds)
    model = root / "m.lt"
    lumitree("reconstruct", ds, "-o", model, "--method", "diffuse")
    return ds, model
