#!/usr/bin/env python3
"""Runs the RFT validation experiments of docs/VALIDATION.md and prints their
tables in Markdown.

Usage: scripts/validation_tables.py [GRANHOP_BINARY]   (default target/release/granhop)

Every run is a real `granhop run` (four processes over iceoryx2); each run's
hops.csv and summary.json are read back. Standard library only.
"""

import csv
import json
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
BINARY = Path(sys.argv[1]) if len(sys.argv) > 1 else ROOT / "target/release/granhop"
CASES = [(-0.2, "five_hops_rft.toml"), (-1.0, "five_hops_rft.toml"), (-4.0, "five_hops_rft_v4.toml")]


def run(config, v0, mode, scale, hops):
    out = Path(tempfile.mkdtemp(prefix="granhop-validation-"))
    cmd = [str(BINARY), "run", str(ROOT / "configs" / config), "--out", str(out),
           "--set", f"hop.impact_velocity_mps={v0}", "--set", f"controller.mode={mode}",
           "--set", f"ground.world_stiffness_scale={scale}", "--set", f"run.hops={hops}"]
    subprocess.run(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, check=False)
    rows = list(csv.DictReader(open(out / "hops.csv"))) if (out / "hops.csv").exists() else []
    summary = json.load(open(out / "summary.json")) if (out / "summary.json").exists() else {}
    status = summary.get("status", "no recording")
    if status != "finished":
        status = f"{status} ({summary.get('failure', '?')})"
    return rows, status


def pct(x):
    return f"{float(x):+.3f}"


def five_hop_table():
    print("| V0 (m/s) | config | hop | η height (%) | velocity error (%) |")
    print("|---|---|---|---|---|")
    for v0, config in CASES:
        rows, status = run(config, v0, "ff+fb", 1.0, 5)
        for r in rows:
            print(f"| {v0} | {config} | {r['hop']} | {pct(r['height_error_pct'])} | {pct(r['velocity_error_pct'])} |")
        if status != "finished":
            print(f"| {v0} | {config} | – | run {status} | |")


def mean_abs(rows, key):
    values = [abs(float(r[key])) for r in rows if r[key] != ""]
    return sum(values) / len(values) if values else float("nan")


def mismatch_table():
    print("| world k_g | V0 (m/s) | hops | FF mean abs η (%) | FF+FB mean abs η (%) | FF+FB / FF | FF run | FF+FB run |")
    print("|---|---|---|---|---|---|---|---|")
    for scale in (0.8, 1.2):
        for v0, config in CASES:
            for hops in (1, 5):
                ff, ff_status = run(config, v0, "ff", scale, hops)
                fb, fb_status = run(config, v0, "ff+fb", scale, hops)
                a, b = mean_abs(ff, "height_error_pct"), mean_abs(fb, "height_error_pct")
                ratio = b / a if a and a == a else float("nan")
                print(f"| ×{scale} | {v0} | {len(ff)}/{len(fb)} of {hops} | {a:.3f} | {b:.3f} | {ratio:.3f} | {ff_status} | {fb_status} |")


if __name__ == "__main__":
    print("### Five hops, FF+FB, nominal ground\n")
    five_hop_table()
    print("\n### Ground stiffer or softer than planned (world only)\n")
    mismatch_table()
