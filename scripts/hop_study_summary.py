"""Summarises scripts/hop_study: per variant and seed the per-hop |eta| (%),
read from each run's hops.csv by column name; writes summary.csv and
summary.md into the study folder and prints the table."""

import csv
import pathlib
import statistics
import sys

study = pathlib.Path(sys.argv[1])
rows = []
for hops in sorted(study.glob("*/seed*/hops.csv")):
    variant, seed = hops.parent.parent.name, hops.parent.name.removeprefix("seed")
    with hops.open() as f:
        etas = [float(r["height_error_pct"]) for r in csv.DictReader(f)]
    rows.append((variant, int(seed), etas))

with (study / "summary.csv").open("w", newline="") as f:
    w = csv.writer(f)
    w.writerow(["variant", "seed", "hops", "eta_pct", "max_abs_eta_pct"])
    for variant, seed, etas in rows:
        w.writerow([variant, seed, len(etas), " ".join(f"{e:+.2f}" for e in etas),
                    f"{max(map(abs, etas)):.2f}" if etas else ""])

lines = ["| variant | seed | η per hop, % | max \\|η\\| % |", "|---|---|---|---|"]
by_variant = {}
for variant, seed, etas in rows:
    worst = max(map(abs, etas)) if etas else float("nan")
    by_variant.setdefault(variant, []).append((worst, etas))
    lines.append(f"| {variant} | {seed} | {', '.join(f'{e:+.2f}' for e in etas)} "
                 f"({len(etas)} hops) | {worst:.2f} |")
lines += ["", "| variant | runs | mean of max \\|η\\| % | all hops mean \\|η\\| % | hops with \\|η\\| < 1 % |",
          "|---|---|---|---|---|"]
for variant, runs in by_variant.items():
    every = [abs(e) for _, etas in runs for e in etas]
    under = sum(1 for e in every if e < 1.0)
    lines.append(f"| {variant} | {len(runs)} | {statistics.mean(w for w, _ in runs):.2f} | "
                 f"{statistics.mean(every):.2f} | {under} of {len(every)} |")
text = "\n".join(lines) + "\n"
(study / "summary.md").write_text(text)
print(text)
