"""Tables of docs/results/fleet (issue 29) from the eval JSON files: goals, LOS, delay with early and
late apart (mean, p95), advisories and fuel per aircraft, learned beside rule and hold.

usage: python3 tools/fleet_tables.py docs/results/fleet > docs/results/fleet/tables.md"""
import json
import pathlib
import sys

d = pathlib.Path(sys.argv[1])
rows = [("case1 (single type, B744)", "eval-case1-single.json"), ("case2 (single type, B744)", "eval-case2-single.json"),
        ("case1-mixed", "eval-mixed-case1.json"), ("case1-dense-mixed", "eval-mixed-case1-dense.json"),
        ("case2-mixed", "eval-mixed-case2.json"),
        ("case3-mixed", "eval-mixed-case3.json"), ("uam", "eval-mixed-uam.json"),
        ("case1, fuel-aware training", "eval-fuel-case1.json"), ("case1-mixed, fuel-aware training", "eval-fuel-case1-mixed.json"),
        ("case1, fuel- and advisory-aware training", "eval-fuel-adv-case1.json"),
        ("case1, fuel- and advisory-aware training, 5 nm ring", "eval-fuel-ring-case1.json")]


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

# three training seeds of the default preset on each mixed sector (seed 1: eval-mixed-X.json, seeds 2
# and 3 for as many iterations as seed 1 ran: eval-mixed-X-seedN.json), against the issue's targets
print()
print("| sector | seed | goals | resolution | LOS pairs | delay [s] | advisories / aircraft | fuel / aircraft [kg] "
      "| vs rule: resolution >=, LOS <=, fuel <=, advisories <= 2x |")
print("|---|---|---|---|---|---|---|---|---|")
for sector in ("case1", "case1-dense", "case2", "case3", "uam"):
    files = [d / f"eval-mixed-{sector}.json"] + [d / f"eval-mixed-{sector}-seed{k}.json" for k in (2, 3)]
    if not all(f.exists() for f in files):
        continue
    docs = [json.loads(f.read_text())["controllers"] for f in files]
    rule = docs[0]["rule"]
    name = sector if sector == "uam" else sector + "-mixed"
    keys = ("mean_goals", "resolution_rate", "los_pairs", "mean_delay_s", "mean_advisories", "mean_fuel_kg")

    def row(label, c):
        fuel = c["mean_fuel_kg"]
        met = [c["resolution_rate"] >= rule["resolution_rate"], c["los_pairs"] <= rule["los_pairs"],
               fuel is not None and fuel <= rule["mean_fuel_kg"], c["mean_advisories"] <= 2 * rule["mean_advisories"]]
        print(f"| {name} | {label} | {c['mean_goals']:.3f} | {c['resolution_rate']:.4f} | {c['los_pairs']:.3f} "
              f"| {c['mean_delay_s']:.1f} | {c['mean_advisories']:.2f} | {fmt(fuel, '.1f')} "
              f"| {' / '.join('yes' if m else 'no' for m in met) if label != 'rule' else ''} |")

    for k, c in enumerate(docs):
        row(str(k + 1), c["learned (greedy)"])
    mean = {key: sum(c["learned (greedy)"][key] for c in docs) / 3 for key in keys}
    row("mean of 3", mean)
    row("rule", rule)

# the fuel-excess configuration (experiments/fuelx-X.json) on the single-type sectors, seed 2024: does
# it beat the rule on goals and fuel together? (eval-fuelx-X.json seed 1, eval-fuelx-X-seedN.json)
print()
print("| sector | seed | goals | LOS pairs | delay [s] | late p95 [s] | advisories / aircraft | fuel / aircraft [kg] "
      "| fuel - rule, paired [kg] (95 %) | vs rule: goals >=, fuel <= |")
print("|---|---|---|---|---|---|---|---|---|---|")
suffix = {"fuelx-buf4": " (4 nm reward ring)", "fuelx-w0.03-adv-ring5": " (w 0.03, per advisory 0.01, 5 nm outer ring)",
          "fuelx-w0.06-adv-ring5": " (w 0.06, per advisory 0.01, 5 nm outer ring)",
          "fuelx-w0.06-adv-ring4": " (w 0.06, per advisory 0.01, 4 nm outer ring)",
          "fuelx-w0.005-adv-ring7": " (w 0.005, per advisory 0.01, 7 nm outer ring)",
          "fuelx-w0.005-adv0.002-ring7": " (w 0.005, per advisory 0.002, 7 nm outer ring)",
          "fuelx-w0.005-adv0.002-ring7-sel0.01": " (the same runs, select_weight 0.01)",
          "fuelx-w0.005-adv0.002-ring7-ent1300": " (w 0.005, per advisory 0.002, 7 nm ring, ent_final 0.005, 1,300 iterations)",
          "fuelx-w0.0125-adv0.002-ring7-ent1150": " (w 0.0125, per advisory 0.002, 7 nm ring, ent_final 0.005, 1,150 iterations)",
          "fuelx-w0.0125-adv0.002-ring6-ent1150": " (the same with a 6 nm ring)"}
shown = {"mixed-case1": "case1-mixed", "mixed-case2": "case2-mixed", "mixed-case3": "case3-mixed"}
for config, sector in (("fuelx", "case1"), ("fuelx", "case2"), ("fuelx-w0.03-adv-ring5", "case2"), ("fuelx", "case1-dense"),
                       ("fuelx-buf4", "case1-dense"), ("fuelx", "case3"), ("fuelx-w0.005-adv-ring7", "case3"),
                       ("fuelx-w0.005-adv0.002-ring7", "case3"), ("fuelx-w0.005-adv0.002-ring7-sel0.01", "case3"),
                       ("fuelx-w0.005-adv0.002-ring7-ent1300", "case3"), ("fuelx-w0.0125-adv0.002-ring7-ent1150", "mixed-case3"),
                       ("fuelx-w0.0125-adv0.002-ring6-ent1150", "mixed-case3"),
                       ("fuelx", "uam"),
                       ("fuelx-w0.03-adv-ring5", "mixed-case1"),
                       ("fuelx-w0.06-adv-ring5", "mixed-case2"), ("fuelx-w0.06-adv-ring4", "mixed-case2"),
                       ("fuelx-w0.03-adv-ring5", "mixed-case3")):
    files = [d / f"eval-{config}-{sector}.json"] + [d / f"eval-{config}-{sector}-seed{k}.json" for k in (2, 3)]
    docs = [json.loads(f.read_text())["controllers"] for f in files if f.exists()]
    if not docs:
        continue
    rule = docs[0]["rule"]

    def fx_row(label, c):
        goals_ok, fuel_ok = c["mean_goals"] >= rule["mean_goals"], c["mean_fuel_kg"] <= rule["mean_fuel_kg"]
        verdict = "" if label in ("rule", "hold") else f"{'yes' if goals_ok else 'no'} / {'yes' if fuel_ok else 'no'}"
        late = c["schedule"]["late_p95_s"]
        paired = c.get("vs_rule", {}).get("fuel_kg")  # eval files made before the paired fuel have none
        paired = f"{paired['mean']:+.2f} [{paired['lo']:+.2f}, {paired['hi']:+.2f}]" if paired else "-"
        print(f"| {shown.get(sector, sector)}{suffix.get(config, '')} | {label} | {c['mean_goals']:.3f} | {c['los_pairs']:.3f} | {c['mean_delay_s']:.1f} "
              f"| {fmt(late, '.0f')} | {c['mean_advisories']:.2f} | {c['mean_fuel_kg']:.2f} | {paired} | {verdict} |")

    for k, c in enumerate(docs):
        fx_row(str(k + 1), c["learned (greedy)"])
    fx_row("rule", rule)
    fx_row("hold", docs[0]["hold"])
