"""End-to-end fixtures: tiny datasets rendered by the add-on once per session."""
import os
import subprocess

import pytest

from e2e_cli import RENDER_DATASET, ROOT, TINY


@pytest.fixture(scope="session")
def datasets(tmp_path_factory):
    root = tmp_path_factory.mktemp("datasets")
    out = {}
    for scene in ("glossy_spheres", "diffuse_only", "two_lights", "three_lights",
                  "sharp_highlight", "textured_glossy", "outdoor_sun_sky", "area_light",
                  "spot_light"):
        path = root / scene
        subprocess.run([RENDER_DATASET, os.path.join(ROOT, "example_scenes", f"{scene}.py"),
                        "-o", str(path), *TINY], check=True, capture_output=True, timeout=900)
        out[scene] = path
    return out
