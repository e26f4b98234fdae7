"""tools/bench's command line."""

import argparse
import os
import sys

from .report import headline, write_report
from .sweep import run_sweep, sweep


def main(argv):
    p = argparse.ArgumentParser(prog="bench", description="lumitree accuracy-versus-time sweep")
    p.add_argument("scene", help="scene script (.py) or .blend")
    p.add_argument("-o", "--output", required=True,
                   help="output folder (reused: finished rows are kept)")
    p.add_argument("--quick", action="store_true", help="a small sweep at 64 px / 8 spp (minutes)")
    args = p.parse_args(argv)
    if not os.path.isfile(args.scene):
        sys.stderr.write(f"bench: error: {args.scene}: scene file not found\n")
        sys.exit(2)
    os.makedirs(args.output, exist_ok=True)
    settings = sweep(args.quick)
    try:
        rows = run_sweep(os.path.abspath(args.scene), os.path.abspath(args.output), settings,
                         progress=lambda m: print(f"bench: {m}", flush=True))
    except RuntimeError as e:
        sys.stderr.write(f"bench: error: {e}\n")
        sys.exit(1)
    path = write_report(rows, os.path.abspath(args.output))
    print(f"\nbench: report {path}")
    print(f"{'method':10} {'views':>5} {'px':>4} {'hl PSNR dB':>10} {'best':>6} {'total s':>8} "
          f"{'B/leaf':>7} {'vs raw':>7} {'render x Cycles':>15}")
    for h in headline(rows):
        vs = f"{h['storage_vs_raw']:.3f}" if h["storage_vs_raw"] is not None else "–"
        print(f"{h['method']:10} {h['views']:5d} {h['resolution']:4d} {h['accuracy_db']:10.2f} "
              f"{h['best_db']:6.2f} {h['total_s']:8.2f} {h['bytes_per_leaf']:7.1f} {vs:>7} "
              f"{h['render_speedup_vs_cycles']:15.2f}")
