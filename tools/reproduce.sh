#!/usr/bin/env bash
# Reproduces the README's results (issue 4): three seeds per case study with the default preset,
# the paper preset in the same time, the harder scenarios, and the generalisation check (the "all" set:
# made with the mlp preset, the default until issue 27).
# Each training is followed by a 200-episode greedy evaluation beside the baselines.
# Writes runs/<name>/ (full logs) and docs/results/<name>/{eval.json,summary.txt}.
# Usage: tools/reproduce.sh [BUILD_DIR]      (about 80 minutes on the 2-core machine)
#        tools/reproduce.sh BUILD_DIR default     (issue 27: the default preset, 3 seeds of each experiments/default-*.json)
#        tools/reproduce.sh BUILD_DIR attention   (issue 11's attention-encoder specialists, 15 min each)
#        tools/reproduce.sh BUILD_DIR timing      (the same with the timing observation, and its generalist)
#        tools/reproduce.sh BUILD_DIR uncertainty (issues 28 and 30: exact- and robust-trained policies, three
#                                                 seeds, the generalist, the realistic level, the sweeps, the
#                                                 shields, the safety runs; ~3 hours)
#        tools/reproduce.sh BUILD_DIR fleet       (issue 29: mixed fleets and the cost of a flight: the four mixed
#                                                 sectors, three seeds, fuel-aware training, single-type re-reports;
#                                                 ~2 hours)
#        tools/reproduce.sh BUILD_DIR dense       (issue 31: uam-dense, ~296 drones in the air: a 10-minute policy,
#                                                 the uam policy zero-shot, rule, hold, capacity; ~25 minutes)
set -euo pipefail
cd "$(dirname "$0")/.."
bin="${1:-build}/airlane"
set_name="${2:-all}"
CASE1_MIN="${CASE1_MIN:-6}"
CASE2_MIN="${CASE2_MIN:-5}"
HARD_MIN="${HARD_MIN:-3}"

run() {  # run NAME MINUTES -- train args...   (SKIP_EXISTING=1 keeps finished runs)
  local name=$1 minutes=$2; shift 3
  if [ "${SKIP_EXISTING:-0}" = 1 ] && [ -f "docs/results/$name/eval.json" ]; then return; fi
  rm -rf "runs/$name"
  "$bin" train --out "runs/$name" --max-minutes "$minutes" --eval-episodes 200 "$@" | tee "runs/$name.log" | tail -14
  mkdir -p "docs/results/$name"
  cp "runs/$name/eval.json" "docs/results/$name/"
  grep -E "^done:|^evaluation" "runs/$name.log" > "docs/results/$name/summary.txt"
}

mkdir -p runs docs/results
if [ "$set_name" = default ]; then
  # the default preset, three seeds per experiment file (issue 27): each file names its sector, budget and evaluation
  for f in experiments/default-*.json; do
    x=$(basename "$f" .json)
    for seed in 1 2 3; do
      if [ "${SKIP_EXISTING:-0}" = 1 ] && [ -f "docs/results/$x-seed$seed/eval.json" ]; then continue; fi
      "$bin" train --experiment "$f" --seed "$seed" --out "runs/$x-seed$seed" > "runs/$x-seed$seed.log"
      mkdir -p "docs/results/$x-seed$seed"
      cp "runs/$x-seed$seed/eval.json" "runs/$x-seed$seed/config.json" "runs/$x-seed$seed/version.txt" "docs/results/$x-seed$seed/"
      grep -E "^done:|^evaluation" "runs/$x-seed$seed.log" > "docs/results/$x-seed$seed/summary.txt"
    done
  done
  exit 0
fi
if [ "$set_name" = fleet ]; then
  R=docs/results/fleet
  # three_seeds NAME SCENARIO ITS [SEED1_ITS]: experiments/NAME.json trained for seeds 1-3, ITS
  # iterations each (ITS = clock: seed 1 by its clock, seeds 2 and 3 for the SEED1_ITS it reached),
  # each evaluated on held-out seed 7 (fuelx-s7/) and on 2024
  # train_seed NAME SEED [LIMITS...]: experiments/NAME.json trained with that seed into runs/NAME (seed
  # 1) or runs/NAME-seedN
  train_seed() {
    local name=$1 seed=$2 sfx=""
    shift 2
    [ "$seed" != 1 ] && sfx="-seed$seed"
    "$bin" train --experiment "experiments/$name.json" --seed "$seed" "$@" --out "runs/$name$sfx" | tail -1
  }
  three_seeds() {
    local name=$1 sc=$2 its=$3 seed sfx k out limit
    for seed in 1 2 3; do
      sfx="" limit=(--iterations "${4:-$its}" --max-minutes 0)
      [ "$seed" != 1 ] && sfx="-seed$seed"
      [ "$seed" = 1 ] && [ "$its" = clock ] && limit=()
      train_seed "$name" "$seed" "${limit[@]}"
      for k in 7 2024; do
        out="$R/eval-$name$sfx.json"
        [ "$k" = 7 ] && out="$R/fuelx-s7/eval-$name$sfx.json"
        "$bin" eval --policy "runs/$name$sfx/ckpt_best.bin" --scenario "$sc" --episodes 200 --seed "$k" --json > "$out"
      done
    done
  }
  # seed 1 only, ITS iterations, evaluated on held-out seed 7: seed7_check NAME SCENARIO ITS
  seed7_check() {
    "$bin" train --experiment "experiments/$1.json" --seed 1 --iterations "$3" --max-minutes 0 --out "runs/$1" | tail -1
    "$bin" eval --policy "runs/$1/ckpt_best.bin" --scenario "$2" --episodes 200 --seed 7 --json > "$R/fuelx-s7/eval-$1.json"
  }
  mkdir -p "$R"
  # the default preset on each mixed sector, and fuel-aware training (reward.fuel_per_kg, no delay term)
  for x in mixed-case1 mixed-case1-dense mixed-case2 mixed-case3 mixed-uam fuel-case1 fuel-case1-mixed fuel-adv-case1 fuel-ring-case1; do
    "$bin" train --experiment "experiments/$x.json" --seed 1 --out "runs/$x" | tail -1
    sc=$(python3 -c 'import json,sys; print(json.load(open(sys.argv[1]))["scenario"])' "experiments/$x.json")
    "$bin" eval --policy "runs/$x/ckpt_best.bin" --scenario "$sc" --episodes 200 --seed 2024 --json > "$R/eval-$x.json"
  done
  # seeds 2 and 3 of the mixed sectors, for as many iterations as seed 1 ran (load-independent)
  for x in mixed-case1:271:case1-mixed mixed-case1-dense:130:case1-dense-mixed mixed-case2:287:case2-mixed mixed-case3:155:case3-mixed mixed-uam:141:uam; do
    IFS=: read -r name n sc <<< "$x"
    for seed in 2 3; do
      "$bin" train --experiment "experiments/$name.json" --seed "$seed" --iterations "$n" --max-minutes 0 \
        --out "runs/$name-seed$seed" | tail -1
      "$bin" eval --policy "runs/$name-seed$seed/ckpt_best.bin" --scenario "$sc" --episodes 200 --seed 2024 --json \
        > "$R/eval-$name-seed$seed.json"
    done
  done
  # the type's envelope observed (observe_envelope) against the same runs without it, 271 iterations, three seeds
  mkdir -p "$R/envelope"
  for seed in 1 2 3; do
    for name in mixed-envelope-case1:env-case1-mixed mixed-case1:mixed-case1; do
      "$bin" train --experiment "experiments/${name%%:*}.json" --seed "$seed" --iterations 271 --max-minutes 0 \
        --out "runs/${name#*:}-ab$seed" | tail -1
      for k in 7 2024; do
        "$bin" eval --policy "runs/${name#*:}-ab$seed/ckpt_best.bin" --scenario case1-mixed --episodes 200 --seed "$k" \
          --json > "$R/envelope/eval-${name#*:}-seed$seed-s$k.json"
      done
    done
  done
  # the fuel beyond the nominal cruise (reward.fuel_excess_per_kg, select_tiebreak fuel): case1 three
  # seeds (10 minutes each), case1-dense and case3 one seed (15 minutes), case1-dense with the 4 nm
  # reward ring three seeds (15 minutes); seed 7 first, then 2024; the
  # case3 variant with the delay term for the iterations its plain run had; the rule-shielded
  # fuel-ring runs that show the plain term's bias to slowing down
  mkdir -p "$R/fuelx-s7"
  for x in fuelx-case1:1:case1 fuelx-case1:2:case1 fuelx-case1:3:case1 fuelx-case1-dense:1:case1-dense fuelx-case3:1:case3 \
           fuelx-buf4-case1-dense:1:case1-dense fuelx-buf4-case1-dense:2:case1-dense fuelx-buf4-case1-dense:3:case1-dense; do
    IFS=: read -r name seed sc <<< "$x"
    sfx=""
    [ "$seed" != 1 ] && sfx="-seed$seed"
    "$bin" train --experiment "experiments/$name.json" --seed "$seed" --out "runs/$name$sfx" | tail -1
    "$bin" eval --policy "runs/$name$sfx/ckpt_best.bin" --scenario "$sc" --episodes 200 --seed 7 --json > "$R/fuelx-s7/eval-$name$sfx.json"
    "$bin" eval --policy "runs/$name$sfx/ckpt_best.bin" --scenario "$sc" --episodes 200 --seed 2024 --json > "$R/eval-$name$sfx.json"
  done
  # the tries that missed on seed 7 (mixed case1: the term, with the advisory term, with w 0.03;
  # case3 with smaller weights)
  for x in fuelx-mixed-case1:case1-mixed fuelx-adv-mixed-case1:case1-mixed fuelx-w0.03-adv-mixed-case1:case1-mixed \
           fuelx-w0.003-case3:case3 fuelx-w0.005-adv-case3:case3; do
    "$bin" train --experiment "experiments/${x%%:*}.json" --seed 1 --out "runs/${x%%:*}" | tail -1
    "$bin" eval --policy "runs/${x%%:*}/ckpt_best.bin" --scenario "${x#*:}" --episodes 200 --seed 7 --json \
      > "$R/fuelx-s7/eval-${x%%:*}.json"
  done
  "$bin" train --experiment experiments/fuelx-adv-case2.json --seed 1 --iterations 750 --max-minutes 0 --out runs/fuelx-adv-case2 | tail -1
  "$bin" eval --policy runs/fuelx-adv-case2/ckpt_best.bin --scenario case2 --episodes 200 --seed 7 --json \
    > "$R/fuelx-s7/eval-fuelx-adv-case2.json"
  "$bin" train --experiment experiments/fuelx-case2.json --seed 1 --iterations 750 --max-minutes 0 --out runs/fuelx-case2 | tail -1
  for k in 7 2024; do
    out="$R/eval-fuelx-case2.json"
    [ "$k" = 7 ] && out="$R/fuelx-s7/eval-fuelx-case2.json"
    "$bin" eval --policy runs/fuelx-case2/ckpt_best.bin --scenario case2 --episodes 200 --seed "$k" --json > "$out"
  done
  # case2: w 0.03 and 0.01 per advisory, without and with the paper's shaping ring cut to 5 nm (15
  # minutes each); without the ring it missed on seed 7
  "$bin" train --experiment experiments/fuelx-w0.03-adv-case2.json --seed 1 --out runs/fuelx-w0.03-adv-case2 | tail -1
  "$bin" eval --policy runs/fuelx-w0.03-adv-case2/ckpt_best.bin --scenario case2 --episodes 200 --seed 7 --json \
    > "$R/fuelx-s7/eval-fuelx-w0.03-adv-case2.json"
  # with the ring: case2 and case1-mixed (seeds 2 and 3 for seed 1's 1,312 and 1,141 iterations)
  three_seeds fuelx-w0.03-adv-ring5-case2 case2 clock 1312
  three_seeds fuelx-w0.03-adv-ring5-mixed-case1 case1-mixed clock 1141
  # the same file on case2-mixed, case3 and case3-mixed (seed 7 only: they missed there; the
  # iterations their 15 minutes ran), then case2-mixed with w 0.06 (3 seeds, 1,258 iterations each)
  seed7_check fuelx-w0.03-adv-ring5-mixed-case2 case2-mixed 1226
  seed7_check fuelx-w0.03-adv-ring5-case3 case3 752
  seed7_check fuelx-w0.03-adv-ring5-mixed-case3 case3-mixed 721
  three_seeds fuelx-w0.06-adv-ring5-mixed-case2 case2-mixed 1258
  "$bin" train --experiment experiments/fuelx-delay-case3.json --seed 1 --iterations 713 --max-minutes 0 \
    --out runs/fuelx-delay-case3 | tail -1
  for k in 7 2024; do
    "$bin" eval --policy runs/fuelx-delay-case3/ckpt_best.bin --scenario case3 --episodes 200 --seed "$k" --json \
      > "$R/fuelx-s7/eval-fuelx-delay-case3-s$k.json"
  done
  # case3: w 0.005 and 0.01 per advisory (fuelx-w0.005-adv-case3) with the shaping ring at 5 and 7 nm,
  # 650 iterations each; the 7 nm ring passed on seed 7 and is flown on 2024 for three seeds, and on
  # case3-mixed on seed 7
  seed7_check fuelx-w0.005-adv-ring5-case3 case3 650
  three_seeds fuelx-w0.005-adv-ring7-case3 case3 650
  seed7_check fuelx-w0.005-adv-ring7-mixed-case3 case3-mixed 650
  # case3: half the advisory cost (0.005; seed 1 missed on seed 7, so not flown on 2024) and a fifth
  # (0.002: seed 1 passed seed 7, so three seeds on 2024), the rest as the 7 nm ring run, 650 iterations
  for seed in 1 2 3; do train_seed fuelx-w0.005-adv0.005-ring7-case3 "$seed" --iterations 650 --max-minutes 0; done
  three_seeds fuelx-w0.005-adv0.002-ring7-case3 case3 650
  # the same runs with select_weight 0.01 (chosen on seed 7: as good or better there on all three):
  # the kept policy the replayed selection picks, flown on 2024
  for sfx in "" -seed2 -seed3; do
    run=runs/fuelx-w0.005-adv0.002-ring7-case3$sfx
    f=$(python3 tools/reselect.py "$run" --weights 0.01 --bin "$bin" | grep -o 'policy [^ ]*' | cut -d' ' -f2)
    "$bin" eval --policy "$f" --scenario case3 --episodes 200 --seed 2024 --json \
      > "$R/eval-fuelx-w0.005-adv0.002-ring7-sel0.01-case3$sfx.json"
  done
  # the 0.002 file with the entropy bonus annealed to 0.005 instead of 0 (ent_final), three seeds,
  # judged on seed 7 below (seed 1 missed there: not flown on 2024)
  for seed in 1 2 3; do train_seed fuelx-w0.005-adv0.002-ring7-ent-case3 "$seed" --iterations 650 --max-minutes 0; done
  # the same for 1,300 iterations on 2 threads (the file says both; about 14.5 minutes quiet): seed 7
  # passed for all three, so all three on 2024 (the committed runs resumed the 650-iteration ones:
  # the schedules end at iteration 400, so the first 650 iterations are these)
  three_seeds fuelx-w0.005-adv0.002-ring7-ent1300-case3 case3 1300
  # case3-mixed: that file resolves far more than the rule but burns 7.4 kg more per aircraft (seed 7);
  # w 0.01 and 0.0125 for 1,150 iterations (w 0.02 and 0.03 were stopped at ~500 iterations, 2 goals
  # below the rule); w 0.0125 passed on seed 7: three seeds on 2024
  seed7_check fuelx-w0.005-adv0.002-ring7-ent1300-mixed-case3 case3-mixed 1300
  seed7_check fuelx-w0.01-adv0.002-ring7-ent1150-mixed-case3 case3-mixed 1150
  three_seeds fuelx-w0.0125-adv0.002-ring7-ent1150-mixed-case3 case3-mixed 1150
  # uam: the fuel-excess term (0.05 per kg: a helicopter burns ~15 kg a flight) and no delay term,
  # 200 iterations (about 3.5 minutes on 2 threads); seed 7 passed for seed 1: three seeds on 2024
  three_seeds fuelx-uam uam 200
  # case2-mixed: the w 0.06 file with the entropy bonus kept (1,250 iterations) missed on seed 7; with a
  # 4 nm ring instead of 5 (1,200 iterations, 479 s on 2 threads) seed 1 passed there: three seeds
  seed7_check fuelx-w0.06-adv-ring5-ent1250-mixed-case2 case2-mixed 1250
  three_seeds fuelx-w0.06-adv-ring4-mixed-case2 case2-mixed 1200
  # case3-mixed: the w 0.0125 file with the ring at 6 nm (822 s on 2 threads): seed 1 passed seed 7 and
  # was flown on 2024; seeds 2 and 3 not yet judged
  seed7_check fuelx-w0.0125-adv0.002-ring6-ent1150-mixed-case3 case3-mixed 1150
  "$bin" eval --policy runs/fuelx-w0.0125-adv0.002-ring6-ent1150-mixed-case3/ckpt_best.bin --scenario case3-mixed \
    --episodes 200 --seed 2024 --json > "$R/eval-fuelx-w0.0125-adv0.002-ring6-ent1150-mixed-case3.json"
  # these runs keep the policy of every evaluation (keep_every 20): each one's scores on the selection
  # episodes beside the rule's, and what a fuel-weighing selection would have chosen
  # selection_table FILE NAME...: FILE's own 6-line header (its title and what it holds), then every
  # kept policy of the three seeds of each NAME
  selection_table() {
    local out=$1 n
    shift
    {
      head -n 6 "$out"
      for n in "$@"; do
        python3 tools/reselect.py "runs/$n" "runs/$n-seed2" "runs/$n-seed3" --table --weights 0,0.01,0.02 \
          --validate 7 --bin "$bin"
      done
    } > "$out.tmp"
    mv "$out.tmp" "$out"
  }
  selection_table "$R/selection-case3.md" fuelx-w0.005-adv-ring7-case3 fuelx-w0.005-adv0.005-ring7-case3 \
    fuelx-w0.005-adv0.002-ring7-case3 fuelx-w0.005-adv0.002-ring7-ent-case3 fuelx-w0.005-adv0.002-ring7-ent1300-case3
  selection_table "$R/selection-case3-mixed.md" fuelx-w0.0125-adv0.002-ring7-ent1150-mixed-case3
  for sc in case3 case1-dense; do
    "$bin" train --experiment "experiments/fuel-ruleshielded-$sc.json" --seed 1 --out "runs/fuel-rs-$sc" | tail -1
    cp "runs/fuel-rs-$sc/eval.json" "$R/eval-fuel-ruleshielded-$sc.json"
  done
  # today's single-type controllers (the uncertainty set's exact-trained ones) with fuel, advisories, early/late
  for c in case1 case2; do
    "$bin" eval --policy "runs/u-exact-$c/ckpt_best.bin" --scenario "$c" --episodes 200 --seed 2024 --json > "$R/eval-$c-single.json"
  done
  python3 tools/fleet_tables.py "$R" > "$R/tables.md"
  exit 0
fi
if [ "$set_name" = dense ]; then
  R=docs/results/dense
  mkdir -p "$R"
  "$bin" train --experiment experiments/dense-uam.json --seed 1 --out runs/dense-uam | tail -1
  "$bin" eval --policy runs/dense-uam/ckpt_best.bin --scenario uam-dense --episodes 16 --seed 2024 --json > "$R/eval-dense-uam.json"
  "$bin" eval --policy runs/mixed-uam/ckpt_best.bin --scenario uam-dense --episodes 16 --seed 2024 --json > "$R/eval-uam-zero-shot.json"
  "$bin" capacity --scenario uam-dense --policy runs/dense-uam/ckpt_best.bin --policy runs/mixed-uam/ckpt_best.bin \
    --baseline rule --baseline hold --scales 4,2,1 --episodes 4 --seed 2024 --json -o "$R/capacity-uam-dense.svg" \
    > "$R/capacity-uam-dense.json"
  exit 0
fi
if [ "$set_name" = uncertainty ]; then
  R=docs/results/uncertainty
  mkdir -p "$R"
  # exact- and robust-trained policies per sector (the timing preset; robust: the levels of
  # experiments/robust-CASE.json drawn per episode), three seeds: seed 1 by the clock, seeds 2 and 3
  # for as many iterations as seed 1 ran (so they do not depend on the machine's load)
  G=runs/u-generalist/ckpt_best.bin
  "$bin" train --scenario-family generated --preset timing --max-minutes 15 --eval-episodes 0 --seed 1 --out runs/u-generalist | tail -1
  for c in case1 case2; do
    ne=170 nr=247; [ "$c" = case2 ] && ne=109 nr=219
    # seed 1 for the iterations its clock-limited run reached (--max-minutes 2.5 / 1.5, robust 4):
    # the committed eval-*-s1-* and robustness files are those earlier runs' policies (the clock
    # stops them at a different point), the realistic 2 x 10^4 safety files this command's (s1')
    "$bin" train --scenario "$c" --preset timing --iterations "$ne" --seed 1 --out "runs/u-exact-$c" | tail -1
    "$bin" train --preset timing --experiment "experiments/robust-$c.json" --iterations "$nr" --seed 1 \
      --out "runs/u-robust-$c" | tail -1
    for seed in 2 3; do
      "$bin" train --scenario "$c" --preset timing --iterations "$ne" --seed "$seed" --out "runs/u-exact-$c-seed$seed" | tail -1
      "$bin" train --preset timing --experiment "experiments/robust-$c.json" --iterations "$nr" --seed "$seed" \
        --out "runs/u-robust-$c-seed$seed" | tail -1
    done
    for seed in 1 2 3; do
      sfx="-seed$seed"; [ "$seed" = 1 ] && sfx=""
      for p in exact robust; do
        for w in exact realistic; do
          "$bin" eval --policy "runs/u-$p-$c$sfx/ckpt_best.bin" --scenario "$c" --episodes 200 --seed 2024 --uncertainty "$w" \
            --shield cpa --json > "$R/eval-$p-s$seed-$c-$w.json"
        done
      done
    done
    "$bin" robustness --scenario "$c" --policy "runs/u-exact-$c/ckpt_best.bin" --policy "runs/u-exact-$c-seed2/ckpt_best.bin" \
      --policy "runs/u-exact-$c-seed3/ckpt_best.bin" --policy "runs/u-robust-$c/ckpt_best.bin" \
      --policy "runs/u-robust-$c-seed2/ckpt_best.bin" --policy "runs/u-robust-$c-seed3/ckpt_best.bin" --policy "$G" \
      --baseline rule --baseline hold --episodes 200 --seed 2024 --json -o "$R/robustness-$c.svg" > "$R/robustness-$c.json"
  done
  # case1-dense and case3: the default preset's policies (tools/reproduce.sh build default trains
  # case3's three seeds; case1-dense's seed 1 here), and the generalist zero-shot everywhere
  D=runs/default-case1-dense-seed1/ckpt_best.bin
  for s in 1 2 3; do
    [ -f "runs/default-case1-dense-seed$s/ckpt_best.bin" ] || "$bin" train --experiment experiments/default-case1-dense.json \
      --seed "$s" --out "runs/default-case1-dense-seed$s" | tail -1
  done
  for w in exact realistic; do
    for s in 1 2 3; do
      "$bin" eval --policy "runs/default-case1-dense-seed$s/ckpt_best.bin" --scenario case1-dense --episodes 200 --seed 2024 \
        --uncertainty "$w" --shield cpa --json > "$R/eval-default-s$s-case1-dense-$w.json"
    done
    for s in 1 2 3; do
      "$bin" eval --policy "runs/default-case3-seed$s/ckpt_best.bin" --scenario case3 --episodes 200 --seed 2024 \
        --uncertainty "$w" --shield cpa --json > "$R/eval-default-s$s-case3-$w.json"
    done
    for c in case1 case2 case3 case1-dense; do
      "$bin" eval --policy "$G" --scenario "$c" --episodes 200 --seed 2024 --uncertainty "$w" --shield cpa --json \
        > "$R/eval-generalist-$c-$w.json"
    done
  done
  "$bin" robustness --scenario case1-dense --policy "$D" --policy runs/default-case1-dense-seed2/ckpt_best.bin \
    --policy runs/default-case1-dense-seed3/ckpt_best.bin --policy "$G" --shield cpa --baseline rule --baseline hold \
    --episodes 200 --seed 2024 --json -o "$R/robustness-case1-dense.svg" > "$R/robustness-case1-dense.json"
  "$bin" robustness --scenario case3 --policy runs/default-case3-seed1/ckpt_best.bin \
    --policy runs/default-case3-seed2/ckpt_best.bin --policy runs/default-case3-seed3/ckpt_best.bin --policy "$G" \
    --baseline rule --baseline hold --episodes 200 --seed 2024 --json -o "$R/robustness-case3.svg" > "$R/robustness-case3.json"
  # robust-trained case1-dense (three seeds) and case3 (seed 1): the default preset, the levels of
  # experiments/robust-C.json, 15 minutes on one thread (all seeds run seed 1's 558 iterations);
  # flown with and behind both shields
  for s in 1 2 3; do
    sfx="-seed$s"; [ "$s" = 1 ] && sfx=""
    "$bin" train --experiment experiments/robust-case1-dense.json --seed "$s" --iterations 558 --max-minutes 0 \
      --out "runs/u-robust-case1-dense$sfx" | tail -1
  done
  "$bin" train --experiment experiments/robust-case3.json --seed 1 --out runs/u-robust-case3 | tail -1
  for w in exact realistic; do
    for s in 1 2 3; do
      sfx="-seed$s"; [ "$s" = 1 ] && sfx=""
      "$bin" eval --policy "runs/u-robust-case1-dense$sfx/ckpt_best.bin" --scenario case1-dense --episodes 200 --seed 2024 \
        --uncertainty "$w" --shield rule --shield cpa --json > "$R/eval-robust-s$s-case1-dense-$w.json"
    done
    "$bin" eval --policy runs/u-robust-case3/ckpt_best.bin --scenario case3 --episodes 200 --seed 2024 \
      --uncertainty "$w" --shield rule --shield cpa --json > "$R/eval-robust-s1-case3-$w.json"
  done
  # case1 robust with a 5 nm reward buffer (experiments/robust-buf5-case1.json; 4 and 6 nm were
  # tried on held-out seed 7), three seeds, flown with and behind both shields
  for s in 1 2 3; do
    sfx="-seed$s"; [ "$s" = 1 ] && sfx=""
    "$bin" train --experiment experiments/robust-buf5-case1.json --seed "$s" --out "runs/u-robust-buf5-case1$sfx" | tail -1
    for w in exact realistic; do
      "$bin" eval --policy "runs/u-robust-buf5-case1$sfx/ckpt_best.bin" --scenario case1 --episodes 200 --seed 2024 \
        --uncertainty "$w" --shield rule --shield cpa --json > "$R/eval-robustbuf-s$s-case1-$w.json"
    done
  done
  # 2 x 10^4 episodes of the robust policies (case1-dense: against the rule), at the realistic level
  # and in the exact world (case1-dense and case3 alone and behind each shield)
  B5=runs/u-robust-buf5-case1/ckpt_best.bin D1=runs/u-robust-case1-dense/ckpt_best.bin R3=runs/u-robust-case3/ckpt_best.bin
  for run in "realistic case1 robust:--policy runs/u-robust-case1/ckpt_best.bin" \
             "realistic case1 robust-shield:--policy runs/u-robust-case1/ckpt_best.bin --shield rule" \
             "realistic case1 robust-buf5:--policy $B5" "realistic case1 robust-buf5-shield:--policy $B5 --shield rule" \
             "realistic case1 robust-buf5-cpa:--policy $B5 --shield cpa" \
             "realistic case2 robust:--policy runs/u-robust-case2/ckpt_best.bin" \
             "realistic case2 robust-shield:--policy runs/u-robust-case2/ckpt_best.bin --shield rule" \
             "realistic case1-dense robust:--policy $D1" "realistic case1-dense robust-shield:--policy $D1 --shield rule" \
             "realistic case1-dense rule:--baseline rule" \
             "exact case1-dense robust:--policy $D1" "exact case1-dense robust-cpa:--policy $D1 --shield cpa" \
             "exact case1-dense robust-shield:--policy $D1 --shield rule" \
             "exact case3 robust:--policy $R3" "exact case3 robust-cpa:--policy $R3 --shield cpa" \
             "exact case3 robust-shield:--policy $R3 --shield rule"; do
    head="${run%%:*}" w="${run%% *}"
    c="${head#* }" c="${c%% *}" name="${head##* }"
    sfx="-realistic"; [ "$w" = exact ] && sfx=""
    # shellcheck disable=SC2086
    "$bin" safety --scenario "$c" ${run#*:} --uncertainty "$w" --episodes 20000 --seed 2024 \
      -o "$R/safety-$c-$name$sfx-2e4.json" > "$R/safety-$c-$name$sfx-2e4.txt" 2>/dev/null
  done
  # the realistic level over 10^5 episodes (2 threads): the rule against the best learned controller
  # of each sector at 2 x 10^4 (case1: robust, 5 nm buffer, behind cpa; case2: robust, unshielded)
  for run in "case1 rule:--baseline rule" "case2 rule:--baseline rule" \
             "case2 robust:--policy runs/u-robust-case2/ckpt_best.bin" "case1 robust-buf5-cpa:--policy $B5 --shield cpa"; do
    head="${run%%:*}" c="${head%% *}" name="${head##* }"
    # shellcheck disable=SC2086
    "$bin" safety --scenario "$c" ${run#*:} --uncertainty realistic --episodes 100000 --seed 2024 --threads 2 \
      -o "$R/safety-$c-$name-realistic-1e5.json" > "$R/safety-$c-$name-realistic-1e5.txt" 2>/dev/null
  done
  # the rule over 10^6 realistic episodes of each sector (10-19 minutes each on the 2-core Zen 5)
  for c in case1 case2 case1-dense case3; do
    "$bin" safety --scenario "$c" --baseline rule --uncertainty realistic --episodes 1000000 --seed 2024 --threads 2 \
      -o "$R/safety-$c-rule-realistic-1e6.json" > "$R/safety-$c-rule-realistic-1e6.txt" 2>/dev/null
  done
  # the best learned controllers of case2 and case1 over 10^6 realistic episodes (35-70 minutes each on the 2-core Zen 5)
  for run in "case2 robust:--policy runs/u-robust-case2/ckpt_best.bin" "case1 robust-buf5-cpa:--policy $B5 --shield cpa"; do
    head="${run%%:*}" c="${head%% *}" name="${head##* }"
    # shellcheck disable=SC2086
    "$bin" safety --scenario "$c" ${run#*:} --uncertainty realistic --episodes 1000000 --seed 2024 --threads 2 \
      -o "$R/safety-$c-$name-realistic-1e6.json" > "$R/safety-$c-$name-realistic-1e6.txt" 2>/dev/null
  done
  # the robust case1-dense policy over a million exact episodes (~70 minutes on one thread), behind
  # the cpa shield over 10^5; robust case3 behind it over 5 x 10^4
  "$bin" safety --scenario case1-dense --policy "$D1" --episodes 1000000 --seed 2024 \
    --threads 1 -o "$R/safety-case1-dense-robust-1e6.json" > "$R/safety-case1-dense-robust-1e6.txt" 2>/dev/null
  "$bin" safety --scenario case1-dense --policy runs/u-robust-case1-dense/ckpt_best.bin --shield cpa --episodes 100000 \
    --seed 2024 --threads 1 -o "$R/safety-case1-dense-robust-cpa-1e5.json" > "$R/safety-case1-dense-robust-cpa-1e5.txt" 2>/dev/null
  "$bin" safety --scenario case3 --policy runs/u-robust-case3/ckpt_best.bin --shield cpa --episodes 50000 \
    --seed 2024 --threads 1 -o "$R/safety-case3-robust-cpa-5e4.json" > "$R/safety-case3-robust-cpa-5e4.txt" 2>/dev/null
  # the robust policies fine-tuned 10 minutes (by the clock) behind the cpa shield
  # (experiments/shielded-C.json) and without it (finetune-exact-C.json, the control); behind cpa
  # over 2 x 10^4 exact episodes, case1-dense over 10^6 (~70 minutes on 2 threads)
  for c in case1-dense case3; do
    "$bin" train --experiment "experiments/shielded-$c.json" --out "runs/shielded-$c" | tail -1
    cp "runs/shielded-$c/eval.json" "$R/eval-shielded-s1-$c-exact.json"  # 200 episodes, alone and behind cpa
    "$bin" train --experiment "experiments/finetune-exact-$c.json" --out "runs/finetune-exact-$c" | tail -1
    "$bin" safety --scenario "$c" --policy "runs/shielded-$c/ckpt_best.bin" --shield cpa --episodes 20000 \
      --seed 2024 --threads 1 -o "$R/safety-$c-shielded-cpa-2e4.json" > "$R/safety-$c-shielded-cpa-2e4.txt" 2>/dev/null
  done
  # the case3 policy trained behind cpa, without it (its goals and NMAC-like pairs against the shielded run's)
  "$bin" safety --scenario case3 --policy runs/shielded-case3/ckpt_best.bin --episodes 20000 --seed 2024 --threads 1 \
    -o "$R/safety-case3-shielded-unshielded-2e4.json" > "$R/safety-case3-shielded-unshielded-2e4.txt" 2>/dev/null
  for c in case1-dense case3; do
    "$bin" safety --scenario "$c" --policy "runs/shielded-$c/ckpt_best.bin" --shield cpa --episodes 1000000 \
      --seed 2024 --threads 2 -o "$R/safety-$c-shielded-cpa-1e6.json" > "$R/safety-$c-shielded-cpa-1e6.txt" 2>/dev/null
  done
  # safety: the rule over a million case1 episodes; the learned policies alone, behind each
  # shield, and the rule, 2 x 10^4 episodes each (exact world; case1, case2 also at the realistic level)
  "$bin" safety --scenario case1 --baseline rule --episodes 1000000 --seed 2024 -o "$R/safety-case1-rule-1e6.json" 2>/dev/null
  "$bin" safety --scenario case2 --baseline rule --episodes 100000 --seed 2024 -o "$R/safety-case2-rule-1e5.json" 2>/dev/null
  for c in case2 case1-dense case3; do  # the rule over a million episodes of the other sectors (15-35 minutes each)
    "$bin" safety --scenario "$c" --baseline rule --episodes 1000000 --seed 2024 -o "$R/safety-$c-rule-1e6.json" \
      > "$R/safety-$c-rule-1e6.txt" 2>/dev/null
  done
  # the learned case1 and case2 policies behind the rule's shield over a million episodes (~40-50 minutes each on 2 cores)
  "$bin" safety --scenario case1 --policy runs/u-exact-case1/ckpt_best.bin --shield rule --episodes 1000000 \
    --seed 2024 -o "$R/safety-case1-shield-1e6.json" > "$R/safety-case1-shield-1e6.txt" 2>/dev/null
  "$bin" safety --scenario case2 --policy runs/u-exact-case2/ckpt_best.bin --shield rule --episodes 1000000 \
    --seed 2024 -o "$R/safety-case2-shield-1e6.json" > "$R/safety-case2-shield-1e6.txt" 2>/dev/null
  P3=runs/default-case3-seed1/ckpt_best.bin
  for c in case1 case2 case1-dense case3; do
    P="runs/u-exact-$c/ckpt_best.bin"
    [ "$c" = case1-dense ] && P=$D
    [ "$c" = case3 ] && P=$P3
    worlds="exact realistic"; [ "$c" = case1-dense ] && worlds=exact
    for w in $worlds; do
      sfx="-realistic"; [ "$w" = exact ] && sfx=""
      for ctl in "learned:--policy $P" "shield:--policy $P --shield rule" "cpa:--policy $P --shield cpa" "rule:--baseline rule"; do
        case "$c:$w:${ctl%%:*}" in case1:exact:rule | case2:exact:rule | case1-dense:*:shield | case3:realistic:shield) continue ;; esac
        # shellcheck disable=SC2086
        "$bin" safety --scenario "$c" ${ctl#*:} --uncertainty "$w" --episodes 20000 --seed 2024 \
          -o "$R/safety-$c-${ctl%%:*}$sfx-2e4.json" > "$R/safety-$c-${ctl%%:*}$sfx-2e4.txt" 2>/dev/null
      done
    done
  done
  # the resolution ceiling: the pairs no speed advisory can avoid, with the baselines checked against it
  for c in case1 case2 case1-dense case3; do
    "$bin" ceiling --scenario "$c" --uncertainty realistic --episodes 200 --seed 2024 --check rule --check hold \
      --check random --json > "$R/ceiling-$c-realistic.json"
    "$bin" ceiling --scenario "$c" --uncertainty realistic --episodes 20000 --seed 2024 --check rule --check hold \
      --json > "$R/ceiling-$c-realistic-2e4.json"
  done
  for u in 0.05 0.1 0.2; do
    "$bin" ceiling --scenario case1 --uncertainty "{\"uncooperative\": $u}" --episodes 200 --seed 2024 --check rule \
      --check hold --json > "$R/ceiling-case1-uncooperative-$u.json"
  done
  # case3 in the exact world: no pair of cooperative aircraft is unavoidable
  "$bin" ceiling --scenario case3 --episodes 200 --seed 2024 --check rule --check hold --check random --json \
    > "$R/ceiling-case3-exact.json"
  # case3: the robust ranges trained behind the cpa shield from the start, 15 minutes on 2 threads
  # (seeds 2 and 3 for the 326 iterations seed 1 ran), at 200 episodes and over 2 x 10^4 realistic ones
  "$bin" train --experiment experiments/robust-shielded-case3.json --seed 1 --out runs/u-robust-shielded-case3 | tail -1
  for s in 2 3; do
    "$bin" train --experiment experiments/robust-shielded-case3.json --seed "$s" --iterations 326 --max-minutes 0 \
      --eval-episodes 0 --out "runs/u-robust-shielded-case3-seed$s" | tail -1
  done
  for s in 1 2 3; do
    P=runs/u-robust-shielded-case3/ckpt_best.bin
    [ "$s" = 1 ] || P="runs/u-robust-shielded-case3-seed$s/ckpt_best.bin"
    for w in exact realistic; do
      "$bin" eval --policy "$P" --scenario case3 --episodes 200 --seed 2024 --uncertainty "$w" --shield cpa --json \
        > "$R/eval-robustcpa-s$s-case3-$w.json"
    done
  done
  for run in "robustcpa:" "robustcpa-cpa:--shield cpa"; do
    # shellcheck disable=SC2086
    "$bin" safety --scenario case3 --policy runs/u-robust-shielded-case3/ckpt_best.bin ${run#*:} --uncertainty realistic \
      --episodes 20000 --seed 2024 -o "$R/safety-case3-${run%%:*}-realistic-2e4.json" \
      > "$R/safety-case3-${run%%:*}-realistic-2e4.txt" 2>/dev/null
  done
  # case3: the same behind the rule's shield (612 iterations in 15 minutes on the 2-core Zen 4;
  # seeds 2 and 3 for those 612), at 200 episodes, along the sweeps and over 2 x 10^4 realistic ones
  "$bin" train --experiment experiments/robust-ruleshielded-case3.json --seed 1 --iterations 612 --max-minutes 0 \
    --out runs/u-robust-ruleshielded-case3 | tail -1
  for s in 2 3; do
    "$bin" train --experiment experiments/robust-ruleshielded-case3.json --seed "$s" --iterations 612 --max-minutes 0 \
      --eval-episodes 0 --out "runs/u-robust-ruleshielded-case3-seed$s" | tail -1
  done
  rs=(runs/u-robust-ruleshielded-case3/ckpt_best.bin runs/u-robust-ruleshielded-case3-seed2/ckpt_best.bin
    runs/u-robust-ruleshielded-case3-seed3/ckpt_best.bin)
  for s in 1 2 3; do
    for w in exact realistic; do
      "$bin" eval --policy "${rs[$((s - 1))]}" --scenario case3 --episodes 200 --seed 2024 --uncertainty "$w" \
        --shield rule --json > "$R/eval-robustrule-s$s-case3-$w.json"
    done
  done
  "$bin" robustness --scenario case3 --policy "${rs[0]}" --policy "${rs[1]}" --policy "${rs[2]}" --baseline rule \
    --baseline hold --episodes 200 --seed 2024 --json -o "$R/robustness-case3-robustrule.svg" \
    > "$R/robustness-case3-robustrule.json"
  for run in "robustrule:${rs[0]}" "robustrule-rule:${rs[0]} --shield rule" "robustrule-cpa:${rs[0]} --shield cpa" \
    "robustrule-s2:${rs[1]}" "robustrule-s3:${rs[2]}"; do
    # shellcheck disable=SC2086
    "$bin" safety --scenario case3 --policy ${run#*:} --uncertainty realistic --episodes 20000 --seed 2024 \
      -o "$R/safety-case3-${run%%:*}-realistic-2e4.json" > "$R/safety-case3-${run%%:*}-realistic-2e4.txt" 2>/dev/null
  done
  # the best learned controllers of case1-dense (robust s1) and case3 (robust s1 trained and flown behind
  # the rule's shield) over 10^6 realistic episodes (one thread each, two at once: 60 and 105 minutes on
  # the 2-core Zen 5)
  "$bin" safety --scenario case1-dense --policy runs/u-robust-case1-dense/ckpt_best.bin --uncertainty realistic \
    --episodes 1000000 --seed 2024 --threads 1 -o "$R/safety-case1-dense-robust-realistic-1e6.json" \
    > "$R/safety-case1-dense-robust-realistic-1e6.txt" 2>/dev/null &
  "$bin" safety --scenario case3 --policy "${rs[0]}" --shield rule --uncertainty realistic --episodes 1000000 \
    --seed 2024 --threads 1 -o "$R/safety-case3-robustrule-rule-realistic-1e6.json" \
    > "$R/safety-case3-robustrule-rule-realistic-1e6.txt" 2>/dev/null
  wait
  # the same case3 policy without its shield over the same 10^6 episodes (one thread: 95 minutes),
  # for issue 30's "goals within 0.1 % of the unshielded policy's"
  "$bin" safety --scenario case3 --policy "${rs[0]}" --uncertainty realistic --episodes 1000000 --seed 2024 \
    --threads 1 -o "$R/safety-case3-robustrule-realistic-1e6.json" > "$R/safety-case3-robustrule-realistic-1e6.txt" 2>/dev/null
  # what made the difference: the cpa experiment for the same 612 iterations, on held-out seed 7
  "$bin" train --experiment experiments/robust-shielded-case3.json --seed 1 --iterations 612 --max-minutes 0 \
    --eval-episodes 0 --out runs/u-robust-shielded-case3-612 | tail -1
  for P in runs/u-robust-shielded-case3-612/ckpt_best.bin "${rs[0]}"; do
    "$bin" safety --scenario case3 --policy "$P" --uncertainty realistic --episodes 20000 --seed 7 2>/dev/null | sed -n 2p
  done
  python3 tools/uncertainty_tables.py "$R" > "$R/tables.md"
  exit 0
fi
if [ "$set_name" = timing ]; then
  tim=(--preset timing)  # experiments/default.json
  for seed in 1 2 3; do run "tim-case1-dense-seed$seed" 15 -- --scenario case1-dense --seed "$seed" "${tim[@]}"; done
  # capacity: trained across densities, three seeds each; seed 1 beside both baselines
  for seed in 1 2 3; do
    run "tim-case1-rates-seed$seed" 10 -- --scenario case1 --arrival-scales 1,0.8,0.6,0.5 --seed "$seed" "${tim[@]}"
    run "tim-case2-rates-seed$seed" 8 -- --scenario case2 --arrival-scales 1,0.7,0.5,0.4 --seed "$seed" "${tim[@]}"
    suffix="-seed$seed" hold=()
    if [ "$seed" = 1 ]; then suffix="" hold=(--baseline hold); fi
    for c in case1 case2; do
      "$bin" capacity --scenario "$c" --policy "runs/tim-$c-rates-seed$seed/ckpt_best.bin" --baseline rule "${hold[@]}" \
        --episodes 200 --seed 2024 --json -o "docs/results/capacity-$c-timing$suffix.svg" \
        > "docs/results/capacity-$c-timing$suffix.json"
    done
  done
  # case2 selected on its densest traffic instead of the mean over densities
  run tim-case2-worst-seed1 15 -- --scenario case2 --arrival-scales 1,0.6,0.5,0.4 --select worst --seed 1 "${tim[@]}"
  "$bin" capacity --scenario case2 --policy runs/tim-case2-worst-seed1/ckpt_best.bin --baseline rule --baseline hold \
    --episodes 200 --seed 2024 --json -o docs/results/capacity-case2-worst.svg > docs/results/capacity-case2-worst.json
  # case2 with a smaller delay weight (0.0003), its capacity on a held-out seed (7) and on 2024
  for seed in 1 2 3; do
    run "tim-case2-rates-d3-seed$seed" 8 -- --scenario case2 --arrival-scales 1,0.7,0.5,0.4 --seed "$seed" \
      --preset timing --reward-delay 0.0003
    for s in 7 2024; do
      "$bin" capacity --scenario case2 --policy "runs/tim-case2-rates-d3-seed$seed/ckpt_best.bin" --episodes 200 \
        --seed "$s" --json -o "docs/results/capacity-case2-d3-seed$seed-s$s.svg" > "docs/results/capacity-case2-d3-seed$seed-s$s.json"
    done
  done
  # case1-dense with a 4 nm separation buffer in the reward, judged on held-out seed 7, then 2024,
  # and counted over 2,000 more episodes (seed 11)
  for seed in 1 2 3; do
    run "buf4-case1-dense-seed$seed" 15 -- --scenario examples/scenarios/case1-dense-buffer4.json --seed "$seed" "${tim[@]}"
    for s in 7 2024; do
      "$bin" eval --policy "runs/buf4-case1-dense-seed$seed/ckpt_best.bin" --scenario case1-dense --episodes 200 --seed "$s" \
        --json > "docs/results/buf4-case1-dense-seed$seed/eval-case1-dense-s$s.json"
    done
    "$bin" sim --scenario case1-dense --policy "runs/buf4-case1-dense-seed$seed/ckpt_best.bin" --envs 1000 --episodes 2 \
      --seed 11 --json > "docs/results/buf4-case1-dense-seed$seed/sim-2000-seed11.json"
  done
  "$bin" sim --scenario case1-dense --policy rule --envs 1000 --episodes 2 --seed 11 --json \
    > docs/results/rule-case1-dense-sim-2000-seed11.json
  # case2's capacity with the 4 nm buffer at the preset's delay weight, on held-out seed 7 and on 2024
  for seed in 1 2 3; do
    run "buf4-case2-rates-seed$seed" 8 -- --scenario case2 --arrival-scales 1,0.7,0.5,0.4 --seed "$seed" "${tim[@]}" --reward-los-nm 4
    for s in 7 2024; do
      "$bin" capacity --scenario case2 --policy "runs/buf4-case2-rates-seed$seed/ckpt_best.bin" --episodes 200 --seed "$s" \
        --json -o "docs/results/capacity-case2-buf4-seed$seed-s$s.svg" > "docs/results/capacity-case2-buf4-seed$seed-s$s.json"
    done
  done
  # time to the paper's score (issue 10): case1 in 2.5 minutes, case2 in 1.5, and the moonshots (2 and 1)
  for seed in 1 2 3; do
    run "tim-case1-2.5min-seed$seed" 2.5 -- --scenario case1 --seed "$seed" "${tim[@]}"
    run "tim-case2-1.5min-seed$seed" 1.5 -- --scenario case2 --seed "$seed" "${tim[@]}"
    run "tim-case1-2min-seed$seed" 2 -- --scenario case1 --seed "$seed" "${tim[@]}"
    run "tim-case2-1min-seed$seed" 1 -- --scenario case2 --seed "$seed" "${tim[@]}"
  done
  # the generalist: generated sectors only, then zero-shot on the built-in ones and 20 held-out generated ones
  run tim-generalist 20 -- --scenario-family generated --seed 1 "${tim[@]}"
  for s in case1 case2 scenarios/case1-rotated.json case1-dense case3; do
    "$bin" eval --policy runs/tim-generalist/ckpt_best.bin --scenario "$s" --episodes 200 --seed 2024 --json
  done > docs/results/tim-generalist/zero-shot.jsonl
  "$bin" eval --policy runs/tim-generalist/ckpt_best.bin --generated 20 --episodes 200 --seed 2024 \
    > docs/results/tim-generalist/generated20.txt
  # the generalist fine-tuned on case1-dense
  run tim-gen-init-case1-dense 15 -- --scenario case1-dense --init runs/tim-generalist/ckpt_best.bin --seed 1 "${tim[@]}"
  exit 0
fi
if [ "$set_name" = attention ]; then
  att=(--preset default --observation paper)  # the default without the timing observation
  run att-case3-seed1 15 -- --scenario case3 --seed 1 "${att[@]}"
  run att-case3-seed2 15 -- --scenario case3 --seed 2 "${att[@]}"
  run att-case3-seed3 15 -- --scenario case3 --seed 3 "${att[@]}"
  run att-case1-dense-seed1 15 -- --scenario case1-dense --seed 1 "${att[@]}"
  for seed in 1 2 3; do
    run "att-case1-seed$seed" 15 -- --scenario case1 --seed "$seed" "${att[@]}"
    run "att-case2-seed$seed" 10 -- --scenario case2 --seed "$seed" "${att[@]}"
  done
  # trained across traffic densities too (for capacity), then the capacity of both kinds beside the baselines
  run att-case1-rates-seed1 15 -- --scenario case1 --arrival-scales 1,0.8,0.6,0.5 --seed 1 "${att[@]}"
  run att-case2-rates-seed1 10 -- --scenario case2 --arrival-scales 1,0.7,0.5,0.4 --seed 1 "${att[@]}"
  for c in case1 case2; do
    "$bin" capacity --scenario "$c" --policy "runs/att-$c-rates-seed1/ckpt_best.bin" --policy "runs/att-$c-seed1/ckpt_best.bin" \
      --baseline rule --baseline hold --episodes 200 --seed 2024 --json -o "docs/results/capacity-$c-attention.svg" \
      > "docs/results/capacity-$c-attention.json"
  done
  exit 0
fi
for seed in 1 2 3; do
  run "case1-seed$seed" "$CASE1_MIN" -- --scenario case1 --seed "$seed" --preset mlp
  run "case2-seed$seed" "$CASE2_MIN" -- --scenario case2 --seed "$seed" --preset mlp
done
# time to the paper's score (issue 10): case1 in 2.5 minutes, case2 in 1.5, fp32 and bf16
for seed in 1 2 3; do
  for prec in fp32 bf16; do
    run "tts-case1-2.5min-$prec-seed$seed" 2.5 -- --scenario case1 --seed "$seed" --precision "$prec" --preset mlp
    run "tts-case2-1.5min-$prec-seed$seed" 1.5 -- --scenario case2 --seed "$seed" --precision "$prec" --preset mlp
  done
done
run case1-paper "$CASE1_MIN" -- --scenario case1 --preset paper --seed 1
run case2-paper "$CASE2_MIN" -- --scenario case2 --preset paper --seed 1
run case1-dense "$HARD_MIN" -- --scenario case1-dense --seed 1 --preset mlp
run case3 "$HARD_MIN" -- --scenario case3 --seed 1 --preset mlp
# generalisation: the case1 policy on sectors it never saw
"$bin" eval --policy runs/case1-seed1/ckpt_best.bin --scenario scenarios/case1-rotated.json --episodes 200 --json \
  > docs/results/generalisation-case1-rotated.json
"$bin" eval --policy runs/case1-seed1/ckpt_best.bin --scenario case1-dense --episodes 200 --json \
  > docs/results/generalisation-case1-dense.json
"$bin" plot runs/case1-seed1 runs/case1-seed2 runs/case1-seed3 runs/case1-paper -o docs/results/case1-curves.svg
"$bin" plot runs/case2-seed1 runs/case2-seed2 runs/case2-seed3 runs/case2-paper -o docs/results/case2-curves.svg
"$bin" plot runs/case1-dense runs/case3 -o docs/results/harder-curves.svg
echo "results in docs/results/"
