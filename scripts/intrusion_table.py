#!/usr/bin/env python3
"""Runs `granhop intrude` for a list of (beta, gamma, speed) cells and prints a
Markdown table of alpha_z and alpha_x, optionally beside a reference alpha
table in the layout of ../shared/data/foot_robot/alpha_mean_of_data123.csv
with the thesis's normalised error (Eq. 2.2):
    eps_i = (alpha_i,DEM - alpha_i,ref) / mean |alpha_i,ref|
(the mean over every cell of the reference table, in absolute value, so
that the signed x table does not average to nearly zero).

Finished cells (their summary.json exists) are not run again.

  python3 scripts/intrusion_table.py configs/intrude_chapter2.toml \\
      --cells=0:90:0.01,0:90:0.03,0:90:0.05 --out runs/chapter2
  python3 scripts/intrusion_table.py configs/intrude_chapter3_grid.toml \\
      --cells=0:90,30:90,-30:90,0:45 --out runs/grid \\
      --reference ../shared/data/foot_robot/alpha_mean_of_data123.csv
"""
import argparse
import json
import math
import os
import subprocess
import sys


def read_reference(path):
    """{'z'|'x': {(beta_rad, gamma_rad): alpha}} from the thesis CSV layout."""
    tables, current, gammas = {}, None, None
    with open(path) as f:
        for line in f:
            line = line.strip()
            if not line:
                continue
            if line.startswith("#"):
                current = "z" if "alpha_z" in line else "x"
                tables[current] = {}
                continue
            cells = line.split(",")
            if cells[0].startswith("beta"):
                gammas = [float(g) for g in cells[1:]]
                continue
            beta = float(cells[0])
            for gamma, value in zip(gammas, cells[1:]):
                tables[current][(beta, gamma)] = float(value)
    return tables


def lookup(table, beta_deg, gamma_deg):
    """The reference cell nearest to the angles (the CSV rounds them to 3 decimals)."""
    b, g = math.radians(beta_deg), math.radians(gamma_deg)
    key = min(table, key=lambda k: abs(k[0] - b) + abs(k[1] - g))
    if abs(key[0] - b) > 0.01 or abs(key[1] - g) > 0.01:
        return None
    return table[key]


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("config")
    ap.add_argument("--cells", required=True,
                    help="comma-separated beta:gamma[:speed] in degrees and m/s, e.g. --cells=0:90,-30:90")
    ap.add_argument("--out", required=True)
    ap.add_argument("--reference")
    ap.add_argument("--granhop", default="target/release/granhop")
    ap.add_argument("--set", action="append", default=[], help="config override, passed on")
    args = ap.parse_args()
    reference = read_reference(args.reference) if args.reference else None
    rows = []
    for cell in args.cells.split(","):
        parts = cell.split(":")
        beta, gamma = float(parts[0]), float(parts[1])
        speed = parts[2] if len(parts) > 2 else None
        name = f"beta{beta:g}_gamma{gamma:g}" + (f"_v{speed}" if speed else "")
        out = os.path.join(args.out, name)
        summary_path = os.path.join(out, "summary.json")
        if not os.path.exists(summary_path):
            cmd = [args.granhop, "intrude", args.config, "--beta", str(beta), "--gamma", str(gamma), "--out", out]
            if speed:
                cmd += ["--speed", speed]
            for s in args.set:
                cmd += ["--set", s]
            print("+", " ".join(cmd), file=sys.stderr, flush=True)
            if subprocess.run(cmd).returncode != 0:
                print(f"{name}: failed", file=sys.stderr)
                continue
        with open(summary_path) as f:
            rows.append((beta, gamma, json.load(f)))
    if reference:
        mean = {k: sum(abs(v) for v in t.values()) / len(t) for k, t in reference.items()}
        print("| β (°) | γ (°) | α_z (N/cm³) | α_z ref | ε_z | α_x (N/cm³) | α_x ref | ε_x | R² z | wall (s) |")
        print("|---|---|---|---|---|---|---|---|---|---|")
    else:
        print("| β (°) | γ (°) | speed (cm/s) | α_z (N/cm³) | R² z | α_x (N/cm³) | R² x | surface z (cm) | wall (s) |")
        print("|---|---|---|---|---|---|---|---|---|")
    for beta, gamma, s in rows:
        az, ax = s["alpha_z_n_per_cm3"], s["alpha_x_n_per_cm3"]
        wall = s["intrusion_wall_time_s"]
        if reference:
            rz, rx = lookup(reference["z"], beta, gamma), lookup(reference["x"], beta, gamma)
            ez = (az - rz) / mean["z"] if rz is not None else float("nan")
            ex = (ax - rx) / mean["x"] if rx is not None else float("nan")
            print(f"| {beta:g} | {gamma:g} | {az:.4f} | {rz} | {ez:+.3f} | {ax:.4f} | {rx} | {ex:+.3f} | {s['r_squared_z']:.3f} | {wall:.0f} |")
        else:
            print(f"| {beta:g} | {gamma:g} | {100 * s['speed_mps']:g} | {az:.4f} | {s['r_squared_z']:.3f} | {ax:.4f} | {s['r_squared_x']:.3f} | {100 * s['surface_z_m']:.2f} | {wall:.0f} |")
    if reference:
        print(f"\nmean |α_ref|: z {mean['z']:.4f}, x {mean['x']:.4f} N/cm³ over {len(reference['z'])} cells")


if __name__ == "__main__":
    main()
