"""Inside Blender: time the import (what lumitree.import_model runs, without its undo step) of a
synthetic PLY of N points with two lobes, against numpy's plain read of the same file, and the
first evaluation of each display.
    blender -b --factory-startup --python tools/bench_import.py -- N"""
import os
import sys
import tempfile
import time

import bpy
import numpy as np

here = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(here, "..", "blender_addon"))
sys.path.insert(0, os.path.join(here, "..", "tests", "blender"))
import lumitree  # noqa: E402
import lumitree.importer  # noqa: E402
import plyfile  # noqa: E402
from lumitree.core.ply import read_lumitree_ply  # noqa: E402

n = int(sys.argv[sys.argv.index("--") + 1])
rng = np.random.default_rng(1)
floats = {"lobe_count": np.full(n, 2, np.float32)}
for k in range(2):
    for f in plyfile.LOBE_FIELDS:
        floats[f"lobe{k}_{f}"] = rng.uniform(0.1, 1, n).astype(np.float32)
with tempfile.TemporaryDirectory() as tmp:
    path = os.path.join(tmp, "bench.ply")
    plyfile.write(path, rng.uniform(-1, 1, (n, 3)).astype(np.float32),
                  rng.uniform(0, 1, (n, 3)).astype(np.float32), floats, voxel_m=0.002)
    t = time.perf_counter()
    read_lumitree_ply(path)
    read_s = time.perf_counter() - t
    bpy.ops.wm.read_factory_settings(use_empty=True)
    lumitree.register()
    results = {}
    for display in ("POINTS", "ICOSPHERES"):
        t = time.perf_counter()
        lumitree.importer.import_model(bpy.context, path, display=display)
        import_s = time.perf_counter() - t
        t = time.perf_counter()
        bpy.context.evaluated_depsgraph_get().update()
        eval_s = time.perf_counter() - t
        results[display] = (import_s, eval_s)
        bpy.data.objects.remove(bpy.data.objects["bench"])
print(f"bench_import: Blender {bpy.app.version_string}, {n} points, {os.cpu_count()} cores")
print(f"  PLY read alone (numpy)        {read_s:7.2f} s   1.00x")
for display, (imp, ev) in results.items():
    print(f"  import ({display:10s})        {imp:7.2f} s  {imp / read_s:5.2f}x   "
          f"then first evaluation of the display {ev:6.2f} s ({ev / read_s:5.2f}x)")
