"""Tables of docs/results/fleet (issue 29) from the eval JSON files: goals, LOS, delay with early and
late apart (mean, p95), advisories and fuel per aircraft, learned beside rule and hold.

usage: python3 tools/fleet_tables.py docs/results/fleet > docs/results/fleet/tables.md"""
import json
import pathlib
import sys

d = pathlib.Path(sys.argv[1])
rows = [("case1 (single type, B744)", "eval-case1-single.json"), ("case2 (single type, B744)", "eval-case2-single.json"),
        ("case1-mixed", "eval-mixed-case1.json"), ("case2-mixed", "eval-mixed-case2.json"),
        ("case3-mixed", "eval-mixed-case3.json"), ("uam", "eval-mixed-uam.json"),
        ("case1, fuel-aware training", "eval-fuel-case1.json"), ("case1-mixed, fuel-aware training", "eval-fuel-case1-mixed.json"),
        ("case1, fuel- and advisory-aware training", "eval-fuel-adv-case1.json")]


def fmt(v, spec):
    return "-" if v is None else format(v, spec)


print("| sector | controller | goals | resolution | LOS pairs | delay [s] | early mean / p95 [s] | late mean / p95 [s] "
      "| advisories / aircraft | fuel / aircraft [kg] |")
print("|---|---|---|---|---|---|---|---|---|---|")
for title, name in rows:
    f = d / name
    if not f.exists():
        continue
    doc = json.loads(f.read_text())
    for ctl, c in doc["controllers"].items():
        s = c["schedule"]
        print(f"| {title} | {ctl} | {c['mean_goals']:.3f} | {c['resolution_rate']:.4f} | {c['los_pairs']:.3f} "
              f"| {c['mean_delay_s']:.1f} | {s['early_mean_s']:.1f} / {fmt(s['early_p95_s'], '.0f')} "
              f"| {s['late_mean_s']:.1f} / {fmt(s['late_p95_s'], '.0f')} | {c['mean_advisories']:.2f} "
              f"| {fmt(c['mean_fuel_kg'], '.1f')} |")
