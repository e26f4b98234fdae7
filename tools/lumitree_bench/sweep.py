"""The sweep: which settings to run, running them with resume, and collecting their rows.

A row is one (capture, reconstruction) setting. Each finished row is one JSON file under
OUTDIR/rows/, written atomically, so an interrupted sweep run again redoes only missing rows.
Captures are cached under OUTDIR/captures/ (a dataset appears only once complete)."""

import hashlib
import json
import os
import subprocess
import time
from dataclasses import dataclass
from typing import Dict, List

from lumitree.core import methods

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", ".."))
BIN = os.path.join(ROOT, "build", "bin")
RENDER_DATASET = os.path.join(ROOT, "tools", "render-dataset")


def method_names() -> List[str]:
    """Every method the build registers (`lumitree methods --json`), in its order."""
    return methods.query(os.path.join(BIN, "lumitree")).names()


@dataclass(frozen=True)
class Capture:
    rings: int
    per_ring: int
    resolution: int
    samples: int
    test_views: int = 8

    @property
    def views(self) -> int:
        return self.rings * self.per_ring

    def key(self, scene: str) -> str:
        return f"{scene}_{self.rings}x{self.per_ring}_{self.resolution}px_{self.samples}spp"


@dataclass(frozen=True)
class Setting:
    capture: Capture
    method: str
    quadtree_edge: int = 64
    voxel_scale: float = 1.0
    max_iterations: int = 50
    axis: str = "method"  # which sweep axis this row belongs to (for the plots)

    def key(self, scene: str) -> str:
        text = json.dumps([self.capture.key(scene), self.method, self.quadtree_edge,
                           self.voxel_scale, self.max_iterations])
        digest = hashlib.sha1(text.encode()).hexdigest()[:8]
        return f"{self.capture.key(scene)}_{self.method}_" + digest


def sweep(quick: bool) -> List[Setting]:
    """The axes of the issue, each a real cost/accuracy trade-off. Views and methods are crossed;
    resolution, quadtree edge, voxel size and iteration caps vary one at a time around a base."""
    if quick:
        base = Capture(8, 8, 64, 8)
        view_axis = [Capture(2, 8, 64, 8), base]
        resolutions = [Capture(8, 8, 32, 8)]
        edges, voxels, iters = [32], [2.0], [5]
    else:
        base = Capture(8, 8, 256, 64)
        view_axis = [Capture(2, 8, 256, 64), Capture(4, 8, 256, 64), base,
                     Capture(8, 16, 256, 64), Capture(16, 16, 256, 64)]
        resolutions = [Capture(8, 8, 128, 64)]
        edges, voxels, iters = [32, 128], [2.0], [5, 10]
    names = method_names()
    out = [Setting(c, m, axis="views") for c in view_axis for m in names]
    out += [Setting(c, m, axis="resolution") for c in resolutions for m in names]
    out += [Setting(base, "auto", quadtree_edge=e, axis="quadtree_edge") for e in edges]
    out += [Setting(base, m, voxel_scale=v, axis="voxel") for v in voxels for m in ("auto", "raw")]
    out += [Setting(base, "auto", max_iterations=i, axis="max_iterations") for i in iters]
    return out


def run(cmd: List[str], log) -> float:
    """Runs a command, returns its wall time in seconds; raises with its stderr on failure."""
    t0 = time.perf_counter()
    proc = subprocess.run(cmd, capture_output=True, text=True)
    dt = time.perf_counter() - t0
    log.write(f"$ {' '.join(cmd)}\n{proc.stderr}")
    if proc.returncode != 0:
        raise RuntimeError(f"{' '.join(cmd[:2])} failed: {proc.stderr.strip().splitlines()[-1:]}")
    return dt


def write_json_atomically(path: str, doc) -> None:
    tmp = path + f".tmp-{os.getpid()}"
    with open(tmp, "w") as f:
        json.dump(doc, f, indent=1)
    os.replace(tmp, path)


def ensure_capture(scene_path: str, capture: Capture, outdir: str, log) -> str:
    """The cached dataset for a capture, rendered if missing. Also measures, once, the time to
    merely decode its train EXRs (lumitree_bench_core), the floor loading is compared to."""
    name = os.path.splitext(os.path.basename(scene_path))[0]
    ds = os.path.join(outdir, "captures", capture.key(name))
    if not os.path.isfile(os.path.join(ds, "transforms.json")):
        os.makedirs(os.path.dirname(ds), exist_ok=True)
        run([RENDER_DATASET, scene_path, "-o", ds, "--rings", str(capture.rings),
             "--per-ring", str(capture.per_ring), "--resolution", str(capture.resolution),
             "--samples", str(capture.samples), "--test-views", str(capture.test_views),
             "--overwrite"], log)
    floor = os.path.join(ds, "decode_floor.json")
    if not os.path.isfile(floor):
        proc = subprocess.run([os.path.join(BIN, "lumitree_bench_core"), ds, "3"],
                              capture_output=True, text=True, check=True)
        write_json_atomically(floor, json.loads(proc.stdout))
    return ds


def measure(scene_path: str, s: Setting, outdir: str, log) -> Dict:
    name = os.path.splitext(os.path.basename(scene_path))[0]
    ds = ensure_capture(scene_path, s.capture, outdir, log)
    work = os.path.join(outdir, "work", s.key(name))
    os.makedirs(work, exist_ok=True)
    lt = os.path.join(BIN, "lumitree")
    model = os.path.join(work, "model.lumitree")
    run([lt, "-q", "reconstruct", ds, "-o", model, "--method", s.method,
         "--quadtree-edge", str(s.quadtree_edge), "--voxel-scale", str(s.voxel_scale),
         "--max-iterations", str(s.max_iterations),
         "--timings", os.path.join(work, "timings.json")], log)
    run([lt, "-q", "render", model, "--dataset", ds, "--split", "test", "-o",
         os.path.join(work, "render"), "--no-png", "--timings", os.path.join(work, "render.json")],
        log)
    render_timing = json.load(open(os.path.join(work, "render.json")))
    run([lt, "compare", os.path.join(work, "render"), "--dataset", ds, "--split", "test",
         "--json", os.path.join(work, "metrics.json")], log)
    info = json.loads(subprocess.run([lt, "info", model], capture_output=True, text=True,
                                     check=True).stdout)
    timings = json.load(open(os.path.join(work, "timings.json")))
    metrics = json.load(open(os.path.join(work, "metrics.json")))
    transforms = json.load(open(os.path.join(ds, "transforms.json")))
    floor = json.load(open(os.path.join(ds, "decode_floor.json")))
    cycles_s = transforms["lumitree"]["timing"]["cycles_seconds"]
    views_total = len(transforms["frames"])
    row = {
        "key": s.key(name), "scene": name, "axis": s.axis,
        "views": s.capture.views, "rings": s.capture.rings, "per_ring": s.capture.per_ring,
        "resolution": s.capture.resolution, "samples": s.capture.samples,
        "method": s.method, "quadtree_edge": s.quadtree_edge, "voxel_scale": s.voxel_scale,
        "max_iterations": s.max_iterations,
        # Capture: Cycles' own time for the train views (what a capture of this size costs).
        "capture_cycles_s": cycles_s * s.capture.views / views_total,
        "cycles_per_view_s": cycles_s / views_total,
        "reconstruct_load_s": timings["load_s"], "reconstruct_octree_s": timings["octree_s"],
        "reconstruct_fit_s": timings["fit_s"], "reconstruct_write_s": timings["write_s"],
        "reconstruct_total_s": timings["total_s"],
        "decode_floor_s": floor["decode_only_s"],
        # Splatting and shading only: process start, model loading and EXR writing excluded.
        "render_per_view_s": render_timing["render_per_view_s"],
        "bytes_per_leaf": info["bytes_per_leaf"], "bytes_total": info["bytes_total"],
        "compression_vs_raw": info["compression_vs_raw"], "leaves": info["leaves"],
        "lobes_per_leaf": info["lobes_per_leaf_mean"],
    }
    row["total_s"] = row["capture_cycles_s"] + row["reconstruct_total_s"]
    row["load_vs_decode_floor"] = (timings["load_s"] + timings["octree_s"]) / floor["decode_only_s"]
    row["render_speedup_vs_cycles"] = row["cycles_per_view_s"] / row["render_per_view_s"]
    for kind in ("interpolation", "extrapolation"):
        m = metrics["mean_by_kind"].get(kind, {})
        for k in ("psnr", "ssim", "highlight_psnr", "yee_fail_fraction"):
            row[f"{kind[:6]}_{k}"] = m.get(k)
    for k in ("psnr", "ssim", "highlight_psnr", "yee_fail_fraction"):
        row[k] = metrics["mean"][k]
    row["work"] = os.path.relpath(work, outdir)
    row["dataset"] = os.path.relpath(ds, outdir)
    return row


def run_sweep(scene_path: str, outdir: str, settings: List[Setting], progress=print) -> List[Dict]:
    rows_dir = os.path.join(outdir, "rows")
    os.makedirs(rows_dir, exist_ok=True)
    name = os.path.splitext(os.path.basename(scene_path))[0]
    rows = []
    with open(os.path.join(outdir, "sweep.log"), "a") as log:
        for i, s in enumerate(settings, 1):
            path = os.path.join(rows_dir, s.key(name) + ".json")
            if os.path.isfile(path):
                rows.append(json.load(open(path)))
                progress(f"[{i}/{len(settings)}] {s.key(name)}: done before, kept")
                continue
            t0 = time.perf_counter()
            row = measure(scene_path, s, outdir, log)
            write_json_atomically(path, row)
            rows.append(row)
            progress(f"[{i}/{len(settings)}] {s.key(name)}: {time.perf_counter() - t0:.1f} s, "
                     f"PSNR {row['psnr']:.2f} dB")
    return rows
