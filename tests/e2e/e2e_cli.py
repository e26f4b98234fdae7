"""Running the lumitree executable from the end-to-end tests."""
import os
import subprocess

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", ".."))
# LUMITREE_BIN runs the suite against another build, such as tools/test --sanitize's.
LUMITREE = os.environ.get("LUMITREE_BIN", os.path.join(ROOT, "build", "bin", "lumitree"))
RENDER_DATASET = os.path.join(ROOT, "tools", "render-dataset")

# 64 px, 8 samples: the full 8 x 8 ring plus 8 test views renders in a few seconds.
TINY = ["--resolution", "64", "--samples", "8"]


def lumitree(*args, check=True):
    proc = subprocess.run([LUMITREE, "-q", *map(str, args)], capture_output=True, text=True,
                          timeout=600)
    if check and proc.returncode != 0:
        raise AssertionError(f"lumitree {' '.join(map(str, args))} failed: {proc.stderr}")
    return proc
