#!/usr/bin/env python3
"""alpha of the thesis author's own published Chrono intrusion runs, fitted as
the author's MATLAB did (Foot-ROBOT data_set/intrude/beta_<B>/plate_plot.m):
each block of output_plate_{forces,positions}.csv is one (gamma, beta) trial
of 3002 rows (a "gamma,beta" row, then t, Fx, Fy, Fz and t, x, y, z, ... per
1 ms, CGS); the surface is the plate's z at the first F_z >= 0.01 N, the depth
that z minus the plate's, and alpha the least-squares slope of F/A
(A = 3.81 x 2.54 cm^2) against depth from the first sample 2 cm deep to the
first 7.54 cm deep. The plate's vertical speed is read from its positions (z is up, the box centred on 0).

    git clone https://github.com/HappyLamb123/Foot-ROBOT
    python3 scripts/chrono_reference_alpha.py Foot-ROBOT/data_set/intrude/beta_0
"""
import csv
import math
import sys

BLOCK = 3002
AREA_CM2 = 3.81 * 2.54


def rows(path):
    with open(path) as f:
        return [[float(v) for v in r] for r in csv.reader(f) if r]


def first_index(values, at_least, start=0):
    """find_index.m: the first index from `start` whose value reaches `at_least`."""
    i = start
    while values[i] < at_least and i < len(values) - 1:
        i += 1
    return i


def fit(xs, ys):
    n = len(xs)
    mx, my = sum(xs) / n, sum(ys) / n
    sxx = sum((x - mx) ** 2 for x in xs)
    sxy = sum((x - mx) * (y - my) for x, y in zip(xs, ys))
    syy = sum((y - my) ** 2 for y in ys)
    if sxx == 0 or syy == 0:
        return math.nan, math.nan
    return sxy / sxx, sxy * sxy / (sxx * syy)


def main():
    if len(sys.argv) != 2:
        sys.exit(__doc__)
    folder = sys.argv[1]
    try:
        forces = rows(f"{folder}/output_plate_forces.csv")
        positions = rows(f"{folder}/output_plate_positions.csv")
    except (OSError, ValueError) as e:
        sys.exit(f"chrono_reference_alpha: {e}")
    # As plate_plot.m: whole blocks only (the files end in a partial one).
    blocks = min(len(forces), len(positions)) // BLOCK
    if blocks == 0:
        sys.exit(f"chrono_reference_alpha: {folder}: fewer than {BLOCK} rows: no whole trial")
    forces, positions = forces[: blocks * BLOCK], positions[: blocks * BLOCK]
    if any(len(r) < 4 for r in forces + positions if len(r) != 2):
        sys.exit(f"chrono_reference_alpha: {folder}: a row with fewer than 4 columns")
    print("gamma_deg,beta_deg,vertical_speed_cm_per_s,surface_z_cm,alpha_z_n_per_cm3,r2_z,alpha_x_n_per_cm3,samples")
    for b in range(blocks):
        head = forces[b * BLOCK]
        f = forces[b * BLOCK + 1 : (b + 1) * BLOCK]
        p = positions[b * BLOCK + 1 : (b + 1) * BLOCK]
        fz = [r[3] for r in f]
        z = [r[3] for r in p]
        top = first_index(fz, 0.01)
        surface = z[top]
        depth = [surface - zi for zi in z]
        lo = first_index(depth, 2.0)
        hi = first_index(depth, 7.54)
        if hi - lo < 3:
            print(f"{head[0]:g},{head[1]:g},,,,,,{hi - lo}")
            continue
        d = depth[lo : hi + 1]
        az, r2 = fit(d, [v / AREA_CM2 for v in fz[lo : hi + 1]])
        ax, _ = fit(d, [r[1] / AREA_CM2 for r in f[lo : hi + 1]])
        speed = (z[lo] - z[hi]) / (p[hi][0] - p[lo][0])
        print(f"{head[0]:g},{head[1]:g},{speed:.3f},{surface:.3f},{az:.4f},{r2:.3f},{ax:.4f},{len(d)}")


if __name__ == "__main__":
    main()
