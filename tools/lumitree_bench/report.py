"""results.csv, results.json, the plots and a self-contained report.html from the sweep's rows."""

import csv
import html
import json
import os
from typing import Dict, List

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from .images import view_grid  # noqa: E402
from .pareto import pareto_front  # noqa: E402

COLUMNS = ["key", "scene", "axis", "method", "views", "rings", "per_ring", "resolution", "samples",
           "quadtree_edge", "voxel_scale", "max_iterations",
           "capture_cycles_s", "cycles_per_view_s", "reconstruct_load_s", "reconstruct_octree_s",
           "reconstruct_fit_s", "reconstruct_write_s", "reconstruct_total_s", "decode_floor_s",
           "load_vs_decode_floor", "render_per_view_s", "render_speedup_vs_cycles", "total_s",
           "bytes_per_leaf", "bytes_total", "compression_vs_raw", "leaves", "lobes_per_leaf",
           "psnr", "ssim", "highlight_psnr", "yee_fail_fraction",
           "interp_psnr", "interp_ssim", "interp_highlight_psnr", "interp_yee_fail_fraction",
           "extrap_psnr", "extrap_ssim", "extrap_highlight_psnr", "extrap_yee_fail_fraction"]

# The accuracy every plot and the Pareto front use: highlight PSNR on interpolation views, where
# view dependence shows and the models are expected to hold (falls back to PSNR).
ACCURACY = "interp_highlight_psnr"


def accuracy(row) -> float:
    v = row.get(ACCURACY)
    return v if v is not None else row["psnr"]


def write_tables(rows: List[Dict], outdir: str) -> None:
    with open(os.path.join(outdir, "results.csv"), "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=COLUMNS, extrasaction="ignore")
        w.writeheader()
        for r in rows:
            w.writerow({k: ("" if r.get(k) is None else r.get(k)) for k in COLUMNS})
    with open(os.path.join(outdir, "results.json"), "w") as f:
        json.dump({"columns": COLUMNS, "accuracy": ACCURACY, "rows": rows}, f, indent=1)


def _by_method(rows):
    out = {}
    for r in rows:
        out.setdefault(r["method"], []).append(r)
    return out


def plots(rows: List[Dict], outdir: str) -> Dict[str, str]:
    files = {}
    colours = {m: plt.cm.tab10(i) for i, m in enumerate(sorted({r["method"] for r in rows}))}

    def scatter(x_key, xlabel, name, front=None):
        fig, ax = plt.subplots(figsize=(6.4, 4.2))
        for m, rs in _by_method(rows).items():
            ax.scatter([r[x_key] for r in rs], [accuracy(r) for r in rs], label=m,
                       color=colours[m], s=18)
        if front is not None:
            ax.plot([rows[i][x_key] for i in front], [accuracy(rows[i]) for i in front], "k--",
                    lw=1, label="Pareto front")
        ax.set_xscale("log")
        ax.set_xlabel(xlabel)
        ax.set_ylabel("highlight PSNR, interpolation views, dB")
        ax.legend(fontsize=7)
        ax.grid(alpha=0.3)
        fig.tight_layout()
        fig.savefig(os.path.join(outdir, name), dpi=110)
        plt.close(fig)
        return name

    files["pareto"] = scatter("total_s", "capture (Cycles) + reconstruct time, s",
                              "pareto_time.png",
                              front=pareto_front([(r["total_s"], -accuracy(r)) for r in rows]))
    files["storage"] = scatter("bytes_per_leaf", "bytes per leaf", "error_storage.png")
    # Error against the number of views, one line per method.
    fig, ax = plt.subplots(figsize=(6.4, 4.2))
    for m, rs in _by_method([r for r in rows if r["axis"] == "views"]).items():
        rs = sorted(rs, key=lambda r: r["views"])
        ax.plot([r["views"] for r in rs], [accuracy(r) for r in rs], "o-", label=m,
                color=colours[m])
    ax.set_xscale("log", base=2)
    ax.set_xlabel("ring views")
    ax.set_ylabel("highlight PSNR, interpolation views, dB")
    ax.legend(fontsize=7)
    ax.grid(alpha=0.3)
    files["views"] = "error_views.png"
    fig.tight_layout()
    fig.savefig(os.path.join(outdir, files["views"]), dpi=110)
    plt.close(fig)
    # Time per stage, stacked.
    fig, ax = plt.subplots(figsize=(max(6.4, 0.35 * len(rows)), 4.2))
    stages = ["capture_cycles_s", "reconstruct_load_s", "reconstruct_octree_s", "reconstruct_fit_s",
              "reconstruct_write_s"]
    bottom = [0.0] * len(rows)
    for st in stages:
        vals = [r[st] for r in rows]
        ax.bar(range(len(rows)), vals, bottom=bottom, label=st.replace("_s", "").replace("_", " "))
        bottom = [b + v for b, v in zip(bottom, vals)]
    ax.set_xticks(range(len(rows)))
    ax.set_xticklabels([f"{r['method']} {r['views']}v {r['resolution']}px" for r in rows],
                       rotation=90, fontsize=6)
    ax.set_yscale("log")
    ax.set_ylabel("seconds")
    ax.legend(fontsize=7)
    files["stages"] = "time_stages.png"
    fig.tight_layout()
    fig.savefig(os.path.join(outdir, files["stages"]), dpi=110)
    plt.close(fig)
    return files


def headline(rows: List[Dict]) -> List[Dict]:
    """Per method: the cheapest setting within 0.5 dB of its best accuracy, and its cost against
    raw (same capture) and against re-rendering the test views with Cycles."""
    out = []
    for m, rs in sorted(_by_method(rows).items()):
        best = max(accuracy(r) for r in rs)
        ok = [r for r in rs if accuracy(r) >= best - 0.5]
        cheap = min(ok, key=lambda r: r["total_s"])
        raw = [r for r in rows if r["method"] == "raw" and r["dataset"] == cheap["dataset"]
               and r["voxel_scale"] == cheap["voxel_scale"]]
        out.append({
            "method": m, "key": cheap["key"], "views": cheap["views"],
            "resolution": cheap["resolution"], "accuracy_db": accuracy(cheap), "best_db": best,
            "total_s": cheap["total_s"], "bytes_per_leaf": cheap["bytes_per_leaf"],
            "storage_vs_raw": cheap["bytes_per_leaf"] / raw[0]["bytes_per_leaf"] if raw else None,
            "reconstruct_vs_raw": (cheap["reconstruct_total_s"] / raw[0]["reconstruct_total_s"]
                                   if raw else None),
            "render_speedup_vs_cycles": cheap["render_speedup_vs_cycles"],
        })
    return out


def _fmt(v):
    if v is None:
        return "–"
    if isinstance(v, float):
        return f"{v:.4g}"
    return html.escape(str(v))


def write_report(rows: List[Dict], outdir: str, grid_views: int = 2) -> str:
    write_tables(rows, outdir)
    files = plots(rows, outdir)
    heads = headline(rows)
    front = pareto_front([(r["total_s"], -accuracy(r)) for r in rows])
    # Image grids: per method, its best row's render of the first few test views.
    grids = {}
    gdir = os.path.join(outdir, "grids")
    os.makedirs(gdir, exist_ok=True)
    for h in heads:
        row = next(r for r in rows if r["key"] == h["key"])
        ds = os.path.join(outdir, row["dataset"])
        doc = json.load(open(os.path.join(ds, "transforms.json")))
        tests = [f for f in doc["frames"] if f["split"] == "test"][:grid_views]
        grids[h["method"]] = []
        for f in tests:
            prefix = os.path.join(gdir, f"{h['method']}_{os.path.basename(f['file_path'])[:-4]}")
            paths = view_grid(os.path.join(ds, f["file_path"]),
                              os.path.join(outdir, row["work"], "render", f["file_path"]), prefix)
            grids[h["method"]].append((f["file_path"], f.get("kind", ""),
                                       {k: os.path.relpath(p, outdir) for k, p in paths.items()}))
    show = ["method", "views", "resolution", "quadtree_edge", "voxel_scale", "max_iterations",
            "total_s", "reconstruct_total_s", "render_per_view_s", "bytes_per_leaf",
            "compression_vs_raw", "psnr", "interp_highlight_psnr", "extrap_highlight_psnr",
            "ssim", "yee_fail_fraction"]
    out = ["<!doctype html><html><head><meta charset='utf-8'>"
           "<title>lumitree: accuracy vs time</title>",
           "<style>body{font-family:sans-serif;margin:2em;max-width:1200px}"
           "table{border-collapse:collapse;font-size:12px}"
           "td,th{border:1px solid #ccc;padding:2px 6px;text-align:right}th{background:#eee}"
           "tr.front{background:#efe}img{image-rendering:pixelated;width:160px}</style>"
           "</head><body>",
           "<h1>What accuracy costs in time</h1>",
           f"<p>{len(rows)} settings. Accuracy: {ACCURACY.replace('_', ' ')} (dB), over Cycles' "
           "glossy pixels of the held-out views between the rings. Time: Cycles' capture of the "
           "train views plus reconstruction. Rows on the Pareto front (no setting is both "
           "cheaper and more accurate) are green.</p>",
           "<h2>Reading</h2><ul>"]
    for i in front:
        r = rows[i]
        out.append(f"<li>On the front: <b>{_fmt(r['method'])}</b>, {r['views']} views, "
                   f"{r['resolution']} px (lq {r['quadtree_edge']}, voxel x{r['voxel_scale']}, "
                   f"{r['max_iterations']} iterations): {accuracy(r):.2f} dB for "
                   f"{r['total_s']:.3g} s, {r['bytes_per_leaf']:.1f} B/leaf.</li>")
    out.append("</ul><h2>Per method: the cheapest setting within 0.5 dB of its best</h2>"
               "<table><tr>")
    hk = ["method", "views", "resolution", "accuracy_db", "best_db", "total_s", "bytes_per_leaf",
          "storage_vs_raw", "reconstruct_vs_raw", "render_speedup_vs_cycles"]
    out += [f"<th>{k}</th>" for k in hk] + ["</tr>"]
    for h in heads:
        out.append("<tr>" + "".join(f"<td>{_fmt(h[k])}</td>" for k in hk) + "</tr>")
    out.append("</table>")
    for key, title in (("pareto", "Accuracy against total time"),
                       ("storage", "Accuracy against storage"),
                       ("views", "Accuracy against the number of views"),
                       ("stages", "Time per stage")):
        out.append(f"<h2>{title}</h2><img style='width:auto;max-width:100%' src='{files[key]}'>")
    out.append("<h2>All settings</h2><table><tr>" + "".join(f"<th>{k}</th>" for k in show)
               + "</tr>")
    for i, r in enumerate(rows):
        cells = "".join(f"<td>{_fmt(r.get(k))}</td>" for k in show)
        out.append(f"<tr class='{'front' if i in front else ''}'>" + cells + "</tr>")
    out.append("</table><h2>Test views: truth | reconstruction | error heat map | Yee failures"
               "</h2><p>Error: mean sRGB difference, full scale at 0.25. Yee: 8 x 8 tiles where "
               "OpenImageIO's compare_Yee fails any pixel.</p>")
    for m, views in grids.items():
        out.append(f"<h3>{html.escape(m)}</h3>")
        for name, kind, p in views:
            images = "".join(f"<img src='{p[k]}' alt='{k}'> "
                             for k in ("truth", "render", "error", "yee"))
            out.append(f"<p>{html.escape(name)} ({html.escape(kind)})<br>" + images + "</p>")
    out.append("<p>Files: <a href='results.csv'>results.csv</a>, "
               "<a href='results.json'>results.json</a>.</p></body></html>")
    path = os.path.join(outdir, "report.html")
    with open(path + ".tmp", "w") as f:
        f.write("\n".join(out))
    os.replace(path + ".tmp", path)
    return path
