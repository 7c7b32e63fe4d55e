#!/usr/bin/env python3
"""Markdown tables of docs/results/uncertainty/ (the files tools/reproduce.sh writes there).

    python3 tools/uncertainty_tables.py docs/results/uncertainty > docs/results/uncertainty/tables.md
"""
import json
import os
import re
import sys

SECTORS = ("case1", "case2", "case1-dense", "case3")
EVAL = re.compile(r"^eval-(?P<policy>[a-z]+)-(?:s(?P<seed>\d)-)?(?P<sector>case\d(?:-dense)?)-(?P<world>exact|realistic)\.json$")


def short(controller):
    """runs/u-exact-case1-seed2/ckpt_best.bin + shield cpa -> exact s2 + shield cpa"""
    path, _, shield = controller.partition(" + shield ")
    m = re.search(r"runs/(u-exact|u-robust-buf5|u-robust-shielded|u-robust-ruleshielded|u-robust|default|u-generalist|shielded|finetune-exact)"
                  r"(?:-case\d(?:-dense)?)?(?:-seed(\d))?/", path)
    if not m:
        return controller
    name = {"u-exact": "exact", "u-robust-buf5": "robust 5 nm", "u-robust-shielded": "robust behind cpa",
            "u-robust-ruleshielded": "robust behind rule", "u-robust": "robust", "default": "default",
            "u-generalist": "generalist", "shielded": "robust + trained behind cpa",
            "finetune-exact": "robust + exact fine-tune"}[m.group(1)]
    if name != "generalist":
        name += f" s{m.group(2) or 1}"
    return name + (f" + shield {shield}" if shield else "")


def label(policy, seed):
    name = {"exact": "exact", "robust": "robust", "robustbuf": "robust 5 nm", "default": "default",
            "generalist": "generalist", "shielded": "robust + trained behind cpa",
            "robustcpa": "robust behind cpa", "robustrule": "robust behind rule"}[policy]
    return name if policy == "generalist" else f"{name} s{seed or 1}"


def load_evals(d, sector):
    """[(policy label, world, controller, entry)], the baselines once per world"""
    rows, seen_baseline = [], set()
    for f in sorted(os.listdir(d)):
        m = EVAL.match(f)
        if not m or m.group("sector") != sector:
            continue
        j = json.load(open(os.path.join(d, f)))
        for name, c in j["controllers"].items():
            if name in ("rule", "hold"):
                if (m.group("world"), name) in seen_baseline:
                    continue
                seen_baseline.add((m.group("world"), name))
                rows.append(("", m.group("world"), name, c))
            else:
                rows.append((label(m.group("policy"), m.group("seed")), m.group("world"), name, c))
    return rows


def evals(rows):
    out = ["| policy | world | controller | goals | resolution | LOS pairs | conflicted | delay [s] | fuel [kg] | shield rate |",
           "|---|---|---|---|---|---|---|---|---|---|"]
    for world in ("exact", "realistic"):
        for pol, w, name, c in sorted((r for r in rows if r[1] == world), key=lambda r: (r[0] == "", r[0], r[2])):
            rate = c.get("shield_intervention_rate")
            out.append(f"| {pol} | {w} | {name} | {c['mean_goals']:.3f} | {c['resolution_rate']:.5f} | "
                       f"{c['los_pairs']:.3f} | {c['conflicted']:.3f} | {c['mean_delay_s']:.1f} | "
                       f"{c.get('mean_fuel_kg', float('nan')):.0f} | {'' if rate is None else f'{rate:.5f}'} |")
    return "\n".join(out)


def summary(rows, sector):
    """at the realistic level: each kind of controller over its seeds against the rule"""
    real = [r for r in rows if r[1] == "realistic"]
    rule = next((r[3] for r in real if r[2] == "rule"), None)
    if rule is None:
        return ""
    groups = {}
    for pol, _, name, c in real:
        if not pol:
            continue
        kind = pol.rsplit(" ", 1)[0] + (" + shield " + name.split(" + shield ")[1] if "+ shield" in name else "")
        groups.setdefault(kind, []).append(c)
    out = [f"\n**{sector} at the realistic level** (seed 2024, 200 episodes per seed; the rule: resolution "
           f"{rule['resolution_rate']:.4f}, {rule['los_pairs']:.3f} LOS pairs per episode)\n",
           "| controller | seeds | resolution: mean (min - max) | LOS pairs per episode: mean (max) | seeds >= the rule's resolution | seeds with fewer LOS pairs than the rule |",
           "|---|---|---|---|---|---|"]
    for kind, cs in sorted(groups.items()):
        res = [c["resolution_rate"] for c in cs]
        los = [c["los_pairs"] for c in cs]
        out.append(f"| {kind} | {len(cs)} | {sum(res) / len(res):.4f} ({min(res):.4f} - {max(res):.4f}) | "
                   f"{sum(los) / len(los):.3f} ({max(los):.3f}) | "
                   f"{sum(r >= rule['resolution_rate'] for r in res)} of {len(cs)} | "
                   f"{sum(x < rule['los_pairs'] for x in los)} of {len(cs)} |")
    return "\n".join(out)


def robustness(path):
    rows = json.load(open(path))
    out, factors = [], []
    for r in rows:
        if r["factor"] not in factors:
            factors.append(r["factor"])
    rule = {r["factor"]: r for r in rows if r["controller"] == "rule"}
    for f in factors:
        sel = [r for r in rows if r["factor"] == f]
        vals = [str(p["value"]) for p in sel[0]["points"]]
        out.append(f"\n**{f}** (resolution rate / LOS pairs per episode / mean delay s; * below the rule's resolution)\n")
        out.append("| controller | " + " | ".join(vals) + " |")
        out.append("|---|" + "---|" * len(vals))
        for r in sel:
            cells = []
            for k, p in enumerate(r["points"]):
                below = f in rule and r["controller"] not in ("rule", "hold") and \
                    p["resolution_rate"] < rule[f]["points"][k]["resolution_rate"]
                cells.append(f'{p["resolution_rate"]:.4f}{"*" if below else ""} / {p["los_pairs"]:.3f} / '
                             f'{p["mean_delay_s"]:.0f}')
            out.append(f"| {short(r['controller'])} | " + " | ".join(cells) + " |")
    # per controller: at how many points of all sweeps it is at or above the rule
    if rule:
        out.append("\n| controller | points at or above the rule's resolution |\n|---|---|")
        names = []
        for r in rows:
            if r["controller"] not in names and r["controller"] not in ("rule", "hold"):
                names.append(r["controller"])
        for n in names:
            ok = tot = 0
            for r in rows:
                if r["controller"] != n or r["factor"] not in rule:
                    continue
                for k, p in enumerate(r["points"]):
                    tot += 1
                    ok += p["resolution_rate"] >= rule[r["factor"]]["points"][k]["resolution_rate"]
            out.append(f"| {short(n)} | {ok} of {tot} |")
    return "\n".join(out)


REALISTIC = {"bias": False, "dropout": 0.0, "ignore": 0.05, "own": False, "position_sigma_nm": 0.25,
             "response_s": [6.0, 18.0], "speed_sigma_kt": 5.0, "uncooperative": 0.05, "wind_max_kt": 50.0}


def world(w):
    """"exact", "realistic" (docs/model.md's level) or the uncertainty block as safety printed it"""
    if not w.startswith("uncertainty "):
        return w
    u = json.loads(w[len("uncertainty "):])
    if u == REALISTIC:
        return "realistic"
    return ", ".join(f"{k} {v}" for k, v in u.items() if v not in (0, False, [0, 0]))  # what is on


def json_files(d, prefix):
    """(name, parsed JSON) of every d/prefix*.json, by name"""
    for f in sorted(os.listdir(d)):
        if f.startswith(prefix) and f.endswith(".json"):
            yield f, json.load(open(os.path.join(d, f)))


def safety(d):
    out = ["| file | controller | world | episodes | flight hours | LOS pairs | LOS per flight hour [95 %] | NMAC | NMAC per flight hour [95 %] | goals | shield rate | episodes/s |",
           "|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for f, j in json_files(d, "safety-"):
        los, nmac = j["los"], j["nmac"]
        out.append(f"| {f} | {short(j['controller'])} | {world(j['world'])} | {j['episodes']} | {j['flight_hours']:.0f} | "
                   f"{los['count']} | {los['per_flight_hour']:.2e} [{los['per_flight_hour_95'][0]:.2e}, "
                   f"{los['per_flight_hour_95'][1]:.2e}] | {nmac['count']} | {nmac['per_flight_hour']:.2e} "
                   f"[{nmac['per_flight_hour_95'][0]:.2e}, {nmac['per_flight_hour_95'][1]:.2e}] | {j['goals']} | "
                   f"{j['shield_intervention_rate']:.5f} | {j['episodes_per_s']:.0f} |")
    return "\n".join(out)


def ceiling(d):
    out = ["| file | sector | world | episodes | flights | unavoidable pairs: both / one uncooperative / both cooperative | aircraft in them | resolution ceiling | checked: resolution (unavoidable pairs avoided) |",
           "|---|---|---|---|---|---|---|---|---|"]
    for f, j in json_files(d, "ceiling-"):
        u = j["unavoidable_pairs"]
        checks = ", ".join(f"{c['controller']} {c['resolution_rate']:.4f} ({c['unavoidable_avoided']})" for c in j["checks"])
        out.append(f"| {f} | {j['scenario']} | {world(j['world'])} | {j['episodes']} | {j['flights']} | "
                   f"{u['both_uncooperative']} / {u['one_uncooperative']} / {u.get('both_cooperative', '-')} | "
                   f"{j['unavoidable_aircraft']} | "
                   f"{j['resolution_ceiling']:.5f} | {checks} |")
    return "\n".join(out)


if __name__ == "__main__":
    d = sys.argv[1]
    for sector in SECTORS:
        rows = load_evals(d, sector)
        if rows:
            print(f"\n### {sector}: 200 greedy episodes, seed 2024\n")
            print(evals(rows))
            print(summary(rows, sector))
        for suffix, title in (("", ""), ("-robustcpa", ", the robust policies trained behind cpa"),
                              ("-robustrule", ", the robust policies trained behind the rule's shield")):
            f = os.path.join(d, f"robustness-{sector}{suffix}.json")
            if os.path.exists(f):
                print(f"\n### {sector}: one factor at a time (the others exact){title}\n")
                print(robustness(f))
    print("\n### Safety runs (seed 2024)\n")
    print(safety(d))
    print("\n### The resolution ceiling (airlane ceiling, seed 2024)\n")
    print(ceiling(d))
