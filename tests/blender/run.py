"""Runs the headless Blender test suite with pytest inside Blender:
    blender -b --factory-startup --python-exit-code 1 --python tests/blender/run.py -- [pytest args]
"""
import os
import sys

import pytest

here = os.path.dirname(os.path.abspath(__file__))
args = sys.argv[sys.argv.index("--") + 1:] if "--" in sys.argv else []
code = pytest.main(["-p", "no:cacheprovider", "-q", here] + args)
sys.stdout.flush()
os._exit(int(code))
