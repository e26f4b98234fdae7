"""The accuracy-versus-time sweep behind tools/bench (stdlib, numpy, matplotlib, OpenImageIO).

It shares the add-on's bpy-free helpers (blender_addon/lumitree/core), as tools/bench-core does."""
import os
import sys

_ADDON = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "blender_addon")
if _ADDON not in sys.path:
    sys.path.insert(0, _ADDON)
