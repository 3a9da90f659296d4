"""Where a single hop's error comes from, read back from its recording: for
each run.mcap under the folders given (an experiment's --out, or run
folders), the first hop's CoM energy error against its plan in height units
(dh + v dv / g) at the stance's end and just after the lift-off, the foot's
depth against the plan's, the grains' force holding it at the stance's end,
and the impulse the robot gained over the lift-off's pull above the plan's
(M times the CoM velocity change, less the plan's).

    python3 scripts/hop_energy.py runs/exp_single

Needs the Python `mcap` package (installed by .ci/run and the README)."""

import json
import pathlib
import sys

from mcap.reader import make_reader

GRAVITY = 9.81


def load(path):
    """The recording's states and its first plan (JSON messages)."""
    states, plan = [], None
    with open(path, "rb") as f:
        for _, channel, message in make_reader(f).iter_messages(topics=["/state", "/plan"]):
            data = json.loads(message.data)
            if channel.topic == "/state":
                states.append(data)
            elif plan is None:
                plan = data
    return states, plan


def first_hop(states, plan):
    """Per plan sample index: (CoM height, CoM velocity, state) from touchdown on."""
    m_b, m_f = plan["body_mass_kg"], plan["foot_mass_kg"]
    total = m_b + m_f
    start, rows = None, {}
    for s in states:
        if start is None and s["touchdown_count"] > 0:
            start = s["sim_time_ns"]
        if start is None:
            continue
        i = round((s["sim_time_ns"] - start) * 1e-9 / plan["sample_period_s"])
        com = (m_b * s["body_height_m"] + m_f * s["foot_height_m"]) / total
        com_v = (m_b * s["body_velocity_mps"] + m_f * s["foot_velocity_mps"]) / total
        rows.setdefault(i, (com, com_v, s))
    return rows, total


def energy_error_mm(rows, plan, i):
    """(g h + v²/2) / g of the CoM minus the plan's, at sample i, mm."""
    h, v, _ = rows[i]
    want_h, want_v = plan["com_height_m"][i], plan["com_velocity_mps"][i]
    return 1e3 * ((h + v * v / (2 * GRAVITY)) - (want_h + want_v * want_v / (2 * GRAVITY)))


def main(folders):
    print("run | foot depth / plan (mm) | stance end: dh (mm), dv (mm/s), energy (mm) | "
          "after the lift-off: energy (mm) | held force (N) | impulse gained in the pull (N s)")
    for folder in folders:
        for mcap in sorted(pathlib.Path(folder).rglob("run.mcap")):
            states, plan = load(mcap)
            if plan is None:
                continue
            rows, total = first_hop(states, plan)
            period = plan["sample_period_s"]
            stance = round(plan["stance_duration_s"] / period)
            pulled = stance + round(plan["lift_off_duration_s"] / period)
            if stance not in rows or pulled not in rows:
                print(f"{mcap.parent} | the first hop did not reach its lift-off")
                continue
            h, v, s = rows[stance]
            dh = 1e3 * (h - plan["com_height_m"][stance])
            dv = 1e3 * (v - plan["com_velocity_mps"][stance])
            gained = total * ((rows[pulled][1] - v)
                              - (plan["com_velocity_mps"][pulled] - plan["com_velocity_mps"][stance]))
            print(f"{mcap.parent} | {1e3 * s['foot_height_m']:.1f} / "
                  f"{1e3 * plan['terminal_foot_height_m']:.1f} | {dh:+.2f}, {dv:+.1f}, "
                  f"{energy_error_mm(rows, plan, stance):+.2f} | "
                  f"{energy_error_mm(rows, plan, pulled):+.2f} | {s['ground_force_n']:.1f} | "
                  f"{gained:+.4f}")


if __name__ == "__main__":
    if len(sys.argv) < 2:
        sys.exit(__doc__)
    main(sys.argv[1:])
