import os
import sys

import bpy
import pytest

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", ".."))
sys.path.insert(0, os.path.join(ROOT, "blender_addon"))
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))


@pytest.fixture
def empty_scene():
    bpy.ops.wm.read_factory_settings(use_empty=True)
    return bpy.context.scene


FIXTURES = os.environ.get("LUMITREE_BLENDER_FIXTURES",
                          os.path.join(ROOT, "build", "test-fixtures", "blender"))


@pytest.fixture(scope="session")
def fixtures():
    """The host-built dataset, model, PLY and renders (tests/blender/build_fixtures.py)."""
    if not os.path.isfile(os.path.join(FIXTURES, "model.ply")):
        pytest.fail(f"{FIXTURES}: no fixtures; tools/test builds them with "
                    "tests/blender/build_fixtures.py")
    return FIXTURES


@pytest.fixture
def addon():
    import lumitree
    bpy.ops.wm.read_factory_settings(use_empty=True)
    lumitree.register()
    yield lumitree
    lumitree.unregister()


def datablock_counts():
    return {k: len(getattr(bpy.data, k)) for k in
            ("objects", "meshes", "materials", "node_groups", "cameras", "images", "collections")}


def pytest_addoption(parser):
    parser.addoption("--foreign-root", action="store_true",
                     help="running inside the Debian 13 root: build/bin/lumitree cannot run")


def pytest_collection_modifyitems(config, items):
    if not config.getoption("--foreign-root"):
        return
    native = [i for i in items if i.get_closest_marker("native")]
    if native:
        # Said out loud, not skipped quietly: these run in the Blender 3.4 tier.
        print(f"\nforeign root: deselected {len(native)} test(s) that run build/bin/lumitree "
              "(Debian 12 libraries); they run in the Blender 3.4 tier")
        config.hook.pytest_deselected(items=native)
        items[:] = [i for i in items if not i.get_closest_marker("native")]


def pytest_configure(config):
    config.addinivalue_line("markers", "native: runs build/bin/lumitree")
