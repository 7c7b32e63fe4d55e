#!/usr/bin/env python3
"""Replay a run's best-checkpoint selection under other selection weights.

A run trained with keep_every = select_every keeps the policy of every evaluation
(ckpt_<iteration>.bin). Selection does not change training (its episodes are held out), so a run
trained once shows what any select_weight would have picked: each kept policy is flown on the
trainer's own screening and confirmation episodes (seed + 1000003 / + 2000003, in the network's
training precision, so the scores are the trainer's), and the trainer's rule is replayed: a
screening score >= the best so far is a candidate, and it wins if its score over screening +
confirmation is >= the best. With --validate SEED each chosen policy (and the rule) is also flown on
that held-out seed, the place to compare weights (never the evaluation seed 2024).

  tools/reselect.py runs/NAME [runs/NAME-seed2 ...] --weights 0,0.01,0.02 [--validate 7] [--table]

--table prints every kept policy's goals, LOS pairs, fuel and advisories over the selection
episodes beside the rule's on the same episodes: whether any policy of the run beat the rule there.

Scores are cached in RUN/reselect/. Runs with a shield or several sectors are refused.
"""
import argparse
import glob
import json
import os
import re
import subprocess
import sys


def fly(binary, policy, episodes, seed, precision, baselines=False):
    cmd = [binary, "eval", "--policy", policy, "--episodes", str(episodes), "--seed", str(seed), "--threads", "1",
           "--precision", precision, "--json"]
    if not baselines:
        cmd.append("--no-baselines")
    out = subprocess.run(cmd, check=True, capture_output=True, text=True).stdout
    return json.loads(out)["controllers"]


def summary(c):
    keys = ("mean_goals", "los_pairs", "mean_fuel_kg", "mean_delay_s", "mean_advisories")
    return {k: c[k] for k in keys}


def cached(path, make):
    if os.path.exists(path):
        with open(path) as f:
            return json.load(f)
    value = make()
    tmp = path + ".tmp"
    with open(tmp, "w") as f:
        json.dump(value, f)
    os.replace(tmp, path)
    return value


def kept_policies(run):
    """(iteration, file) of every kept policy, and the last one when it was evaluated but not kept."""
    its = []
    for f in glob.glob(os.path.join(run, "ckpt_*.bin")):
        m = re.fullmatch(r"ckpt_(\d+)\.bin", os.path.basename(f))
        if m:
            its.append((int(m.group(1)), f))
    with open(os.path.join(run, "metrics.csv")) as f:
        rows = [line.rstrip("\n").split(",") for line in f]
    last = int(float(rows[-1][0]))
    evaluated = rows[-1][rows[0].index("eval_goals")] != "nan"  # a run's end is, unless it was stopped
    if its and evaluated and last not in [i for i, _ in its]:
        its.append((last, os.path.join(run, "ckpt_last.bin")))
    return sorted(its)


def replay(scores, weight, tiebreak, screen_n, confirm_n):
    """The trainer's selection (train/selection.cpp) over the cached scores: the chosen iteration."""
    w = weight if weight > 0 else (1e-5 if tiebreak == "fuel" else 1e-4)

    def score(goals, fuel, delay):
        return goals - w * (fuel if tiebreak == "fuel" else max(0.0, delay))

    best, chosen = -float("inf"), None
    for it, s, c in scores:
        sg = score(s["mean_goals"], s["mean_fuel_kg"], s["mean_delay_s"])
        if sg < best:
            continue
        if confirm_n > 0:
            n = screen_n + confirm_n
            mix = {k: (screen_n * s[k] + confirm_n * c[k]) / n for k in ("mean_goals", "mean_fuel_kg", "mean_delay_s")}
            sg = score(mix["mean_goals"], mix["mean_fuel_kg"], mix["mean_delay_s"])
        if sg >= best:
            best, chosen = sg, it
    return chosen


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("runs", nargs="+")
    ap.add_argument("--weights", default="0", help="select_weight values, comma-separated (0: the tiebreak only)")
    ap.add_argument("--validate", type=int, help="fly each chosen policy and the rule on this held-out seed")
    ap.add_argument("--validate-episodes", type=int, default=200)
    ap.add_argument("--table", action="store_true",
                    help="print every kept policy's scores over the selection episodes, beside the rule's")
    ap.add_argument("--bin", default="build/airlane")
    a = ap.parse_args()
    weights = [float(w) for w in a.weights.split(",")]
    for run in a.runs:
        with open(os.path.join(run, "config.json")) as f:
            cfg = json.load(f)
        if cfg.get("shield") or cfg.get("family") or cfg.get("arrival_scales"):
            sys.exit(f"{run}: trained behind a shield or on several sectors: not replayed here")
        seed, prec = int(cfg["seed"]), cfg["precision"]
        screen_n, confirm_n = int(cfg["select_episodes"]), int(cfg["confirm_episodes"])
        cache = os.path.join(run, "reselect")
        os.makedirs(cache, exist_ok=True)
        pols = kept_policies(run)
        if not pols:
            sys.exit(f"{run}: no kept policies (train with --set keep_every=<select_every>)")
        scores = []
        for it, f in pols:
            s = cached(os.path.join(cache, f"screen-{it}.json"),
                       lambda: summary(fly(a.bin, f, screen_n, seed + 1000003, prec)["learned (greedy)"]))
            c = cached(os.path.join(cache, f"confirm-{it}.json"),
                       lambda: summary(fly(a.bin, f, confirm_n, seed + 2000003, prec)["learned (greedy)"])) \
                if confirm_n > 0 else None
            scores.append((it, s, c))
        files = dict(pols)
        if a.table:
            both = lambda s, c, k: (screen_n * s[k] + confirm_n * c[k]) / (screen_n + confirm_n) if c else s[k]
            rs = cached(os.path.join(cache, "rule-screen.json"),
                        lambda: summary(fly(a.bin, pols[0][1], screen_n, seed + 1000003, prec, True)["rule"]))
            rc = cached(os.path.join(cache, "rule-confirm.json"),
                        lambda: summary(fly(a.bin, pols[0][1], confirm_n, seed + 2000003, prec, True)["rule"])) \
                if confirm_n > 0 else None
            print(f"\n{run}: over the {screen_n} + {confirm_n} selection episodes\n")
            print("| iteration | goals | LOS pairs | fuel [kg] | advisories |")
            print("|---|---|---|---|---|")
            for it, s, c in scores + [("rule", rs, rc)]:
                print(f"| {it} | {both(s, c, 'mean_goals'):.3f} | {both(s, c, 'los_pairs'):.3f} | "
                      f"{both(s, c, 'mean_fuel_kg'):.2f} | {both(s, c, 'mean_advisories'):.2f} |")
            print()
        rule = None
        if a.validate is not None:
            rule = cached(os.path.join(cache, f"rule-{a.validate}.json"),
                          lambda: summary(fly(a.bin, pols[0][1], a.validate_episodes, a.validate, "fp32", True)["rule"]))
            print(f"{run}: rule on seed {a.validate}: goals {rule['mean_goals']:.3f}, LOS {rule['los_pairs']:.3f}, "
                  f"fuel {rule['mean_fuel_kg']:.2f} kg")
        for w in weights:
            it = replay(scores, w, cfg.get("select_tiebreak", "delay"), screen_n, confirm_n)
            s = next(s for i, s, _ in scores if i == it)
            line = f"{run}: weight {w:g}: iteration {it}, policy {files[it]} (screening goals {s['mean_goals']:.3f}, " \
                   f"fuel {s['mean_fuel_kg']:.2f} kg)"
            if a.validate is not None:
                v = cached(os.path.join(cache, f"validate-{a.validate}-{it}.json"),
                           lambda: summary(fly(a.bin, files[it], a.validate_episodes, a.validate, "fp32")
                                           ["learned (greedy)"]))
                ok = v["mean_goals"] >= rule["mean_goals"] and v["mean_fuel_kg"] <= rule["mean_fuel_kg"]
                line += f"; seed {a.validate}: goals {v['mean_goals']:.3f}, LOS {v['los_pairs']:.3f}, " \
                        f"fuel {v['mean_fuel_kg']:.2f} kg, advisories {v['mean_advisories']:.2f}" \
                        f"{' (goals >= and fuel <= the rule)' if ok else ''}"
            print(line)


if __name__ == "__main__":
    main()
