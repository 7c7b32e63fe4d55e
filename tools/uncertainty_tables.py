#!/usr/bin/env python3
"""Markdown tables of docs/results/uncertainty/ (the files tools/reproduce.sh writes there).

    python3 tools/uncertainty_tables.py docs/results/uncertainty > docs/results/uncertainty/tables.md
"""
import json
import os
import sys


def short(controller):
    c = controller
    for tag, name in (("u-robust", "robust"), ("u-exact", "exact-trained"), ("default-case", "default preset")):
        if tag in c:
            c = name + (" + shield" if "shield" in controller else "")
    return c


def robustness(path):
    rows = json.load(open(path))
    out = []
    factors = []
    for r in rows:
        if r["factor"] not in factors:
            factors.append(r["factor"])
    for f in factors:
        sel = [r for r in rows if r["factor"] == f]
        vals = [str(p["value"]) for p in sel[0]["points"]]
        out.append(f"\n**{f}** (resolution rate / LOS pairs per episode / mean delay s)\n")
        out.append("| controller | " + " | ".join(vals) + " |")
        out.append("|---|" + "---|" * len(vals))
        for r in sel:
            cells = [f'{p["resolution_rate"]:.4f} / {p["los_pairs"]:.3f} / {p["mean_delay_s"]:.0f}' for p in r["points"]]
            out.append(f"| {short(r['controller'])} | " + " | ".join(cells) + " |")
    return "\n".join(out)


def evals(d, sector):
    out = ["| policy | world | controller | goals | resolution | LOS pairs | conflicted | delay [s] | shield rate |",
           "|---|---|---|---|---|---|---|---|---|"]
    for p in ("exact", "robust"):
        for w in ("exact", "realistic"):
            f = os.path.join(d, f"eval-{p}-{sector}-{w}.json")
            if not os.path.exists(f):
                continue
            j = json.load(open(f))
            for name, c in j["controllers"].items():
                if p == "robust" and name in ("rule", "hold"):
                    continue  # the same rows as beside the exact-trained policy
                rate = c.get("shield_intervention_rate")
                out.append(f"| {p}-trained | {w} | {name} | {c['mean_goals']:.3f} | {c['resolution_rate']:.5f} | "
                           f"{c['los_pairs']:.3f} | {c['conflicted']:.3f} | {c['mean_delay_s']:.1f} | "
                           f"{'' if rate is None else f'{rate:.5f}'} |")
    return "\n".join(out)


def safety(d):
    out = ["| file | controller | episodes | flight hours | LOS pairs | LOS per flight hour [95 %] | NMAC | NMAC per flight hour [95 %] | shield rate | episodes/s |",
           "|---|---|---|---|---|---|---|---|---|---|"]
    for f in sorted(os.listdir(d)):
        if not (f.startswith("safety-") and f.endswith(".json")):
            continue
        j = json.load(open(os.path.join(d, f)))
        los, nmac = j["los"], j["nmac"]
        out.append(f"| {f} | {short(j['controller'])} | {j['episodes']} | {j['flight_hours']:.0f} | {los['count']} | "
                   f"{los['per_flight_hour']:.2e} [{los['per_flight_hour_95'][0]:.2e}, {los['per_flight_hour_95'][1]:.2e}] | "
                   f"{nmac['count']} | {nmac['per_flight_hour']:.2e} [{nmac['per_flight_hour_95'][0]:.2e}, {nmac['per_flight_hour_95'][1]:.2e}] | "
                   f"{j['shield_intervention_rate']:.5f} | {j['episodes_per_s']:.0f} |")
    return "\n".join(out)


if __name__ == "__main__":
    d = sys.argv[1]
    for sector in ("case1", "case2"):
        print(f"\n### {sector}: 200 greedy episodes, seed 2024\n")
        print(evals(d, sector))
        f = os.path.join(d, f"robustness-{sector}.json")
        if os.path.exists(f):
            print(f"\n### {sector}: one factor at a time (the others exact)\n")
            print(robustness(f))
    print("\n### Safety runs (seed 2024)\n")
    print(safety(d))
