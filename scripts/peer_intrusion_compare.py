#!/usr/bin/env python3
"""Puts the stress-depth curves of one plate intrusion run in granhop and in
LIGGGHTS (scripts/peer_intrusion) side by side.

Both plates start at the same place in the same bed and move at the same
speed, so both curves are put on one depth axis: the plate's descent minus the
descent at which granhop found the surface (its first lasting F_z >= the
threshold). Each code's alpha_z is the slope of sigma_z against that depth over
the fit window of granhop's config (2-7.5 cm), with its R^2, and its mean
sigma_z over the same window; the curves are compared point by point as means
over 2.5 mm depth bins.

    python3 scripts/peer_intrusion_compare.py runs/peer_intrusion

Reads OUT/granhop/{summary.json,forces.csv} and OUT/liggghts/plate_force.txt
(columns: step time dz_plate Fx Fy Fz); writes OUT/curves.csv,
OUT/comparison.csv and, with matplotlib, OUT/curves.png and OUT/curves.svg.
"""
import csv
import json
import math
import sys

BIN_CM = 0.25
N_PER_CM2 = 1e-4  # Pa in N/cm^2


def fit(points):
    """Least-squares line (slope, intercept, r2) through (x, y) points."""
    n = len(points)
    if n < 3:
        return None
    mx = sum(x for x, _ in points) / n
    my = sum(y for _, y in points) / n
    sxx = sum((x - mx) ** 2 for x, _ in points)
    sxy = sum((x - mx) * (y - my) for x, y in points)
    syy = sum((y - my) ** 2 for _, y in points)
    if sxx == 0:
        return None
    slope = sxy / sxx
    r2 = sxy * sxy / (sxx * syy) if syy > 0 else 1.0
    return slope, my - slope * mx, r2


def granhop_samples(folder):
    """(depth_cm, sigma_x, sigma_z) of granhop's run, and its summary."""
    summary = json.load(open(f"{folder}/summary.json"))
    start_z = summary["plate_start_center_m"][2]
    surface_descent = start_z - summary["surface_z_m"]
    area = summary["plate_area_m2"]
    samples = []
    for row in csv.DictReader(open(f"{folder}/forces.csv")):
        descent = start_z - float(row["plate_z_m"])
        depth_cm = (descent - surface_descent) * 100
        samples.append(
            (depth_cm, float(row["fx_n"]) / area * N_PER_CM2, float(row["fz_n"]) / area * N_PER_CM2)
        )
    return samples, summary, surface_descent


def liggghts_samples(path, speed, surface_descent, area):
    """(depth_cm, sigma_x, sigma_z) of the peer's plate force file."""
    samples = []
    with open(path) as f:
        for line in f:
            if line.startswith("#") or not line.strip():
                continue
            step, time, _dz, fx, _fy, fz = map(float, line.split())
            depth_cm = (speed * time - surface_descent) * 100
            samples.append((depth_cm, fx / area * N_PER_CM2, fz / area * N_PER_CM2))
    return samples


def first_contact(samples, threshold_n_per_cm2):
    """Depth of the first sample whose sigma_z reaches the threshold."""
    return next((d for d, _, z in samples if z >= threshold_n_per_cm2), None)


def binned(samples, top_cm):
    """{bin centre: (mean sigma_x, mean sigma_z)} over BIN_CM bins from 0."""
    sums = {}
    for d, x, z in samples:
        if 0 <= d < top_cm:
            k = int(d // BIN_CM)
            s = sums.setdefault(k, [0.0, 0.0, 0])
            s[0] += x
            s[1] += z
            s[2] += 1
    return {round((k + 0.5) * BIN_CM, 4): (s[0] / s[2], s[1] / s[2]) for k, s in sums.items()}


def describe(samples, window):
    """alpha_z fit and mean sigma_z over the depth window, cm."""
    inside = [(d, z) for d, _, z in samples if window[0] <= d <= window[1]]
    line = fit(inside)
    mean = sum(z for _, z in inside) / len(inside) if inside else math.nan
    return line, mean, len(inside)


def plot(out, curves, lines, window, title):
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        print("matplotlib not installed: no plot (apt-get install python3-matplotlib)")
        return
    fig, ax = plt.subplots(figsize=(7, 5))
    colours = {"granhop": "tab:blue", "LIGGGHTS": "tab:orange"}
    for code, samples in curves.items():
        ax.plot([d for d, _, _ in samples], [z for _, _, z in samples], lw=0.4,
                alpha=0.35, color=colours[code])
        bins = binned(samples, window[1] + 0.5)
        keys = sorted(bins)
        ax.plot(keys, [bins[k][1] for k in keys], "o-", ms=3, color=colours[code],
                label=f"{code} (2.5 mm bins)")
        slope, intercept, r2 = lines[code]
        ax.plot(window, [slope * window[0] + intercept, slope * window[1] + intercept], "--",
                color=colours[code], label=f"{code} fit: α_z = {slope:.3f} N/cm³, R² = {r2:.3f}")
    ax.axvspan(window[0], window[1], color="0.93", zorder=0)
    ax.set_xlabel("depth below granhop's surface (cm)")
    ax.set_ylabel("σ_z (N/cm²)")
    ax.set_xlim(-0.5, window[1] + 0.5)
    ax.set_title(title)
    ax.legend(fontsize=8)
    fig.tight_layout()
    for ext in ("png", "svg"):
        fig.savefig(f"{out}/curves.{ext}", dpi=130)
    print(f"wrote {out}/curves.png, {out}/curves.svg")


def main():
    if len(sys.argv) != 2:
        sys.exit(__doc__)
    out = sys.argv[1]
    try:
        ours, summary, surface_descent = granhop_samples(f"{out}/granhop")
        area = summary["plate_area_m2"]
        peer = liggghts_samples(
            f"{out}/liggghts/plate_force.txt", summary["speed_mps"], surface_descent, area
        )
        window = [d * 100 for d in summary["fit_depth_m"]]
    except (OSError, KeyError, TypeError, ValueError) as e:
        sys.exit(f"peer_intrusion_compare: {out}: {e}")
    curves = {"granhop": ours, "LIGGGHTS": peer}
    threshold = 0.01 / area * N_PER_CM2
    rows, lines = [], {}
    for code, samples in curves.items():
        line, mean, n = describe(samples, window)
        if line is None:
            sys.exit(f"peer_intrusion_compare: {code} has no samples in {window} cm")
        lines[code] = line
        rows.append({
            "code": code,
            "alpha_z_n_per_cm3": f"{line[0]:.4f}",
            "r_squared_z": f"{line[2]:.4f}",
            "mean_sigma_z_n_per_cm2": f"{mean:.4f}",
            "samples_in_fit": n,
            "first_contact_depth_cm": (
                "n/a" if (c := first_contact(samples, threshold)) is None else f"{c:.3f}"
            ),
        })
    with open(f"{out}/comparison.csv", "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)
    g, p = (float(r["alpha_z_n_per_cm3"]) for r in rows)
    gm, pm = (float(r["mean_sigma_z_n_per_cm2"]) for r in rows)
    ours_bins, peer_bins = binned(ours, window[1] + 0.5), binned(peer, window[1] + 0.5)
    with open(f"{out}/curves.csv", "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["depth_cm", "granhop_sigma_z_n_per_cm2", "liggghts_sigma_z_n_per_cm2",
                    "granhop_sigma_x_n_per_cm2", "liggghts_sigma_x_n_per_cm2"])
        for k in sorted(set(ours_bins) & set(peer_bins)):
            w.writerow([k, f"{ours_bins[k][1]:.5f}", f"{peer_bins[k][1]:.5f}",
                        f"{ours_bins[k][0]:.5f}", f"{peer_bins[k][0]:.5f}"])
    in_window = [k for k in ours_bins if window[0] <= k <= window[1] and k in peer_bins]
    rel = [ours_bins[k][1] / peer_bins[k][1] - 1 for k in in_window if peer_bins[k][1] > 0]
    for r in rows:
        print(", ".join(f"{k} {v}" for k, v in r.items()))
    if p <= 0 or pm <= 0 or not rel:
        sys.exit("peer_intrusion_compare: LIGGGHTS's plate carries no load in the fit window")
    print(f"granhop / LIGGGHTS: alpha_z {g / p:.3f}, mean sigma_z over {window[0]:g}-{window[1]:g} cm "
          f"{gm / pm:.3f}; per 2.5 mm bin in the window: median {sorted(rel)[len(rel) // 2]:+.1%}, "
          f"range {min(rel):+.1%} … {max(rel):+.1%} ({len(rel)} bins)")
    print(f"wrote {out}/comparison.csv, {out}/curves.csv")
    plot(out, curves, lines, window,
         f"Same bed, same plate: granhop vs LIGGGHTS, {summary['speed_mps'] * 100:g} cm/s")


if __name__ == "__main__":
    main()
