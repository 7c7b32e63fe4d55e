#!/usr/bin/env bash
# the airlane command as a user meets it: exit codes, messages, the dump, determinism
set -u
bin="$1"
src="$2"
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
fail=0
# shellcheck source=lib.sh
source "$(dirname "$0")/lib.sh"

# scenario check: good files, and bad ones with the file, field and what was expected; exit 2
expect 0 "ok: scenario \"case1\", 3 routes, 2 conflict points" -- "$bin" scenario check "$src/scenarios/case1.json"
expect 0 "M1 merge of R1 and R2 at (0.00, 0.00)" -- "$bin" scenario check case2
printf '{\n "routes": [\n  {"waypoints": [[0, 0], [1, 0]]},\n ]\n}\n' > "$tmp/comma.json"
expect 2 "$tmp/comma.json: parse error at line 4" -- "$bin" scenario check "$tmp/comma.json"
printf '{"routes": [{"waypoints": [[0, 0], [1, 0]], "arrival": {"choice_s": []}}]}' > "$tmp/empty.json"
expect 2 "$tmp/empty.json: routes[0].arrival.choice_s: expected a non-empty array of gaps in seconds" -- "$bin" scenario check "$tmp/empty.json"
expect 1 "/nonexistent.json: cannot open (No such file or directory)" -- "$bin" scenario check /nonexistent.json
# a sector above the slot bound (5 routes of 100 nm, an aircraft every second)
python3 -c "import json,sys; json.dump({'aircraft_per_episode': 6000, 'routes': [{'name': 'R%d' % k,
  'waypoints': [[0, 10 * k], [100, 10 * k]], 'arrival': {'choice_s': [1]}} for k in range(5)]}, open(sys.argv[1], 'w'))" \
  "$tmp/slots.json"
expect 2 "$tmp/slots.json: routes: need 8695 aircraft slots, more than the 4096 supported" -- "$bin" scenario check "$tmp/slots.json"
expect 1 "/nonexistent-config.json: cannot open (No such file or directory)" -- "$bin" train --config /nonexistent-config.json --out "$tmp/x"
expect 2 "not a built-in scenario" -- "$bin" sim --scenario case7
expect 2 "unknown baseline \"fast\"" -- "$bin" sim --policy fast --envs 1 --episodes 1
expect 2 "--envs" -- "$bin" sim --envs 0

# the dump: exact header, one row per acting aircraft per step, same seed -> same file
"$bin" sim --scenario case2 --envs 3 --episodes 1 --policy random --seed 4 --dump "$tmp/a.csv" > /dev/null || fail=1
"$bin" sim --scenario case2 --envs 3 --episodes 1 --policy random --seed 4 --dump "$tmp/b.csv" --threads 1 --impl scalar > /dev/null || fail=1
"$bin" sim --scenario case2 --envs 3 --episodes 1 --policy random --seed 5 --dump "$tmp/c.csv" > /dev/null || fail=1
head -1 "$tmp/a.csv" | grep -qx "env,episode,t_s,ac,route,along_nm,x_nm,y_nm,cas_kt,tas_kt,action,reward,los,closest_nm,conflicted" || { echo "FAIL: header"; fail=1; }
cmp -s "$tmp/a.csv" "$tmp/b.csv" || { echo "FAIL: same seed, different dump (simd/2 threads vs scalar/1 thread)"; fail=1; }
cmp -s "$tmp/a.csv" "$tmp/c.csv" && { echo "FAIL: another seed gave the same dump"; fail=1; }
# every aircraft of the episode appears, with ids 0..29 in each instance
ids=$(awk -F, 'NR > 1 && $1 == 0 {print $4}' "$tmp/a.csv" | sort -un | wc -l)
[ "$ids" -eq 30 ] || { echo "FAIL: instance 0 dumped $ids aircraft, want 30"; fail=1; }
ls "$tmp" | grep -q tmp && { echo "FAIL: temporary file left behind"; fail=1; }

# targets that are not regular files are written in place, never replaced: a FIFO streams, a
# device node stays a device (nodes made here, never the real /dev entries), "-" is stdout
mkfifo "$tmp/fifo"
cat "$tmp/fifo" > "$tmp/fifo.out" &
reader=$!
"$bin" sim --scenario case2 --envs 3 --episodes 1 --policy random --seed 4 --dump "$tmp/fifo" > /dev/null \
  || { echo "FAIL: dump into a FIFO"; fail=1; }
wait $reader
[ -p "$tmp/fifo" ] || { echo "FAIL: the FIFO was replaced"; fail=1; }
cmp -s "$tmp/fifo.out" "$tmp/a.csv" || { echo "FAIL: FIFO stream differs from the file dump"; fail=1; }
"$bin" sim --scenario case2 --envs 3 --episodes 1 --policy random --seed 4 --dump - > "$tmp/stdout.out" \
  || { echo "FAIL: dump to stdout"; fail=1; }
grep -qx "env,episode,t_s,ac,route,along_nm,x_nm,y_nm,cas_kt,tas_kt,action,reward,los,closest_nm,conflicted" "$tmp/stdout.out" \
  || { echo "FAIL: --dump - did not write the dump to stdout"; fail=1; }
if mknod "$tmp/null" c 1 3 2>/dev/null && mknod "$tmp/full" c 1 7 2>/dev/null && echo x > "$tmp/null" 2>/dev/null; then
  "$bin" sim --scenario case2 --envs 1 --episodes 1 --dump "$tmp/null" > /dev/null || { echo "FAIL: dump into a device"; fail=1; }
  [ -c "$tmp/null" ] || { echo "FAIL: the device node was replaced by a file"; fail=1; }
  expect 1 "$tmp/full: write failed (No space left on device)" -- "$bin" sim --scenario case2 --envs 1 --episodes 1 --dump "$tmp/full"
  [ -c "$tmp/full" ] || { echo "FAIL: the full device node was replaced"; fail=1; }
else
  echo "note: cannot make device nodes here (not root, or nodev); device checks skipped"
fi
expect 1 "$tmp/nodir/x.csv: cannot create (No such file or directory)" -- "$bin" sim --scenario case2 --envs 1 --episodes 1 --dump "$tmp/nodir/x.csv"
expect 1 "$tmp: cannot write (Is a directory)" -- "$bin" sim --scenario case2 --envs 1 --episodes 1 --dump "$tmp"

# runs that check what training writes, not what it selects: the best checkpoint chosen on 4 episodes
# (the preset's 256 and their confirmation would be most of such a run's time)
quick_select="--select-episodes 4 --confirm-episodes 0"

# training: a stop signal saves a checkpoint and exits 128 + signal; --resume continues where it stopped
#   stop_and_resume SIGNAL RC MESSAGE [--resume]
stop_and_resume() {
  local sig=$1 want=$2 msg=$3 resume=${4:-}
  "$bin" train --preset mlp --scenario case2 --envs 8 $quick_select --iterations 100000 --out "$tmp/run" $resume > "$tmp/train.log" 2>&1 &
  local pid=$!
  # until it trains (its handlers are in place): on a resume ckpt_best.bin is there from the start,
  # and on a busy machine start-up can take longer than the second we wait after
  for _ in $(seq 1 300); do
    [ -f "$tmp/run/ckpt_best.bin" ] && grep -q "^iter" "$tmp/train.log" && break
    sleep 0.2
  done
  sleep 1
  kill -"$sig" $pid
  wait $pid
  local rc=$?
  [ $rc -eq "$want" ] || { echo "FAIL: $sig exit code $rc, want $want"; cat "$tmp/train.log"; fail=1; }
  grep -q "$msg: saved $tmp/run/ckpt_last.bin" "$tmp/train.log" || { echo "FAIL: no save message on $sig"; fail=1; }
  local it
  it=$(awk -F, 'END {print $1}' "$tmp/run/metrics.csv")
  "$bin" train --preset mlp --scenario case2 --envs 8 $quick_select --iterations $((it + 2)) --out "$tmp/run" --resume > "$tmp/resume.log" 2>&1 \
    || { echo "FAIL: resume after $sig"; cat "$tmp/resume.log"; fail=1; }
  grep -q "resumed at iteration $it" "$tmp/resume.log" || { echo "FAIL: resume after $sig did not start at $it"; fail=1; }
  [ "$(awk -F, 'END {print $1}' "$tmp/run/metrics.csv")" -eq $((it + 2)) ] || { echo "FAIL: metrics after $sig resume"; fail=1; }
}
stop_and_resume INT 130 interrupted
# SIGTERM is what batch schedulers send
stop_and_resume TERM 143 terminated --resume
# a temporary left by a process killed mid-write (kill -9) is removed when the run starts again;
# one of a live process is not
echo partial > "$tmp/run/ckpt_last.bin.tmp.4194302"
echo live > "$tmp/run/ckpt_last.bin.tmp.$$"
it=$(awk -F, 'END {print $1}' "$tmp/run/metrics.csv")
"$bin" train --preset mlp --scenario case2 --envs 8 $quick_select --iterations $((it + 1)) --out "$tmp/run" --resume > /dev/null 2>&1 \
  || { echo "FAIL: resume beside a stale temporary"; fail=1; }
[ -e "$tmp/run/ckpt_last.bin.tmp.4194302" ] && { echo "FAIL: stale temporary not removed"; fail=1; }
[ -e "$tmp/run/ckpt_last.bin.tmp.$$" ] || { echo "FAIL: a live process's temporary was removed"; fail=1; }
rm -f "$tmp/run/ckpt_last.bin.tmp.$$"
expect 2 "resume with the same" -- "$bin" train --preset mlp --scenario case2 --envs 9 $quick_select --iterations 1 --out "$tmp/run" --resume
echo '{"lr": "fast"}' > "$tmp/bad.json"
expect 2 "$tmp/bad.json: lr: expected a number, got \"fast\"" -- "$bin" train --config "$tmp/bad.json" --out "$tmp/x"
echo '{"envs": 5000000000}' > "$tmp/bad.json"   # found by fuzz_config: wrapped silently before
expect 2 "$tmp/bad.json: envs: expected a whole number below 2^31, got 5000000000" -- "$bin" train --config "$tmp/bad.json" --out "$tmp/x"
echo '{"param_ema": 1}' > "$tmp/bad.json"
expect 2 "$tmp/bad.json: param_ema: expected a decay below 1, got 1" -- "$bin" train --config "$tmp/bad.json" --out "$tmp/x"
echo '{"shield": "wall"}' > "$tmp/bad.json"
expect 2 "$tmp/bad.json: shield: unknown shield \"wall\" (expected rule or cpa)" -- "$bin" train --config "$tmp/bad.json" --out "$tmp/x"
expect 2 "--shield-penalty: shield_penalty: expected a non-negative number, got -1" -- "$bin" train --shield cpa --shield-penalty -1 --out "$tmp/x"
echo '{"encoder": "transformer"}' > "$tmp/enc.json"
expect 2 "$tmp/enc.json: encoder: expected paper or attention, got \"transformer\"" -- "$bin" train --config "$tmp/enc.json" --out "$tmp/x"
echo '{"heads": 0}' > "$tmp/heads.json"
expect 2 "$tmp/heads.json: enc_dim, heads, head_dim: expected 1-4096, 1-64, 1-512, got 32, 0, 16" -- "$bin" train --config "$tmp/heads.json" --out "$tmp/x"
expect 2 "scenario_patch (over case1): neighbours: expected" -- "$bin" train --neighbours 17 --out "$tmp/x"
expect 2 "--arrival-scales: arrival_scales: expected comma-separated numbers in (0, 100], got \"fast\"" -- "$bin" train --arrival-scales 1,fast --out "$tmp/x"
echo '{"arrival_scales": "1,-2"}' > "$tmp/scales.json"
expect 2 "$tmp/scales.json: arrival_scales: expected comma-separated numbers in (0, 100], got \"-2\"" -- "$bin" train --config "$tmp/scales.json" --out "$tmp/x"
"$bin" train --scenario case2 --envs 16 --iterations 1 $quick_select --arrival-scales 1,0.5 --out "$tmp/scaled" > "$tmp/scaled.log" \
  || { echo "FAIL: training across arrival scales"; fail=1; }
grep -q "on case2@x1 and 1 more sectors" "$tmp/scaled.log" || { echo "FAIL: the banner names the scaled sectors"; fail=1; }
# an attention policy over 5 neighbours flies case2 (3 in its file) with its own 5: eval, sim, capacity
"$bin" train --scenario case2 --envs 16 --iterations 1 $quick_select --encoder attention --neighbours 5 --out "$tmp/att" > "$tmp/att.log" \
  || { echo "FAIL: attention training"; fail=1; }
grep -q "attention encoder, 5 neighbours" "$tmp/att.log" || { echo "FAIL: the banner names the encoder"; fail=1; }
"$bin" eval --policy "$tmp/att/ckpt_last.bin" --scenario case2 --episodes 2 --no-baselines > /dev/null || { echo "FAIL: eval of an attention policy"; fail=1; }
"$bin" sim --scenario case2 --envs 1 --episodes 1 --policy "$tmp/att/ckpt_last.bin" --dump-policy "$tmp/att_pol.csv" > /dev/null \
  || { echo "FAIL: sim with an attention policy"; fail=1; }
head -1 "$tmp/att_pol.csv" | grep -q ",in_45,p_0," || { echo "FAIL: the attention policy sees 6 + 8 x 5 inputs"; fail=1; }
"$bin" capacity --scenario case2 --policy "$tmp/att/ckpt_last.bin" --scales 1 --episodes 2 --json > /dev/null \
  || { echo "FAIL: capacity of an attention policy"; fail=1; }
# the timing observation: named in the banner; sim flies the policy with it (block 0's last input,
# in_13, is the paper's constant 0.15 or padding 0 otherwise)
expect 2 "scenario_patch (over case1): observation: expected \"paper\" or \"timing\", got \"eta\"" -- "$bin" train --observation eta --out "$tmp/x"
"$bin" train --preset mlp --scenario case2 --envs 16 --iterations 1 $quick_select --observation timing --out "$tmp/tim" > "$tmp/tim.log" \
  || { echo "FAIL: training with the timing observation"; fail=1; }
grep -q "3 neighbours, timing observation" "$tmp/tim.log" || { echo "FAIL: the banner names the observation"; fail=1; }
"$bin" sim --scenario case2 --envs 2 --episodes 1 --policy "$tmp/tim/ckpt_last.bin" --dump-policy "$tmp/tim_pol.csv" > /dev/null \
  || { echo "FAIL: sim with a timing policy"; fail=1; }
awk -F, 'NR > 1 && $18 != 0 && $18 != 0.15 { n++ } END { exit !(n > 0) }' "$tmp/tim_pol.csv" \
  || { echo "FAIL: sim did not observe with the policy's timing observation"; fail=1; }
# --select: a bad value is refused; the choice is kept in the run's config
expect 2 "--select" -- "$bin" train --select best --out "$tmp/x"
expect 2 "scenario_patch (over case2): reward.outer_nm: expected" -- "$bin" train --scenario case2 --reward-los-nm 11 --out "$tmp/los"
[ -e "$tmp/los" ] && { echo "FAIL: a refused training left its run directory behind"; fail=1; }
printf '{"scenario_patch": {"reward": {"los_nm": 2000}}}' > "$tmp/los.json"
expect 2 "scenario_patch (over case1): reward.los_nm: expected" -- "$bin" train --config "$tmp/los.json" --out "$tmp/x"
printf '{"scenario_patch": 4}' > "$tmp/los.json"
expect 2 "$tmp/los.json: scenario_patch: expected a JSON object, got 4" -- "$bin" train --config "$tmp/los.json" --out "$tmp/x"
# a pre-issue-27 file: its overrides land in the patch (0 = the scenario's: the preset's key removed)
printf '{"reward_los_nm": 4, "neighbours": 0}' > "$tmp/old.json"
"$bin" train --config "$tmp/old.json" --dry-run | python3 -c "import json,sys; c=json.load(sys.stdin); assert c['scenario_patch']['reward'] == {'delay_per_s': 0.001, 'los_nm': 4} and 'neighbours' not in c['scenario_patch'], c" \
  || { echo "FAIL: an old config's override did not land in the patch"; fail=1; }
# every setting has a flag, listed in --help with its help text
"$bin" train --help > "$tmp/train_help.txt"
for key in $("$bin" train --dry-run | python3 -c "import json,sys; print(' '.join(json.load(sys.stdin)))"); do
  grep -qE -- "--${key//_/-}[ ,]" "$tmp/train_help.txt" || { echo "FAIL: train --help lacks --${key//_/-}"; fail=1; }
done
"$bin" train --dry-run --max-grad-norm 2 --normalize-adv false --scenario-patch '{"aircraft_per_episode": 20}' --set scenario_patch.reward.los_nm=4 \
  | python3 -c "import json,sys; c=json.load(sys.stdin); assert c['max_grad_norm'] == 2 and c['normalize_adv'] is False and c['scenario_patch']['aircraft_per_episode'] == 20 and c['scenario_patch']['reward']['los_nm'] == 4, c" \
  || { echo "FAIL: the generated flags"; fail=1; }
expect 2 "--seed: At Most 1 required but received 2" -- "$bin" train --seed 1 --seed 2 --dry-run
"$bin" train --scenario case1 --scenario case2 --dry-run | grep -q '"scenario": "case1,case2"' || { echo "FAIL: --scenario repeated"; fail=1; }
"$bin" train --scenario case2 --arrival-scales 1,0.5 --select worst --envs 16 --iterations 1 $quick_select --out "$tmp/sel" > /dev/null \
  || { echo "FAIL: training with --select worst"; fail=1; }
grep -q '"select": "worst"' "$tmp/sel/config.json" || { echo "FAIL: config.json keeps select"; fail=1; }
head -c 1000 "$tmp/run/ckpt_last.bin" > "$tmp/trunc.bin"
expect 2 "truncated or padded" -- "$bin" eval --policy "$tmp/trunc.bin" --episodes 1

# a learned policy: the dump of its exact inputs and outputs, one row per acting aircraft per step
"$bin" sim --scenario case2 --envs 2 --episodes 1 --policy "$tmp/run/ckpt_last.bin" --seed 3 \
  --dump "$tmp/p_traj.csv" --dump-policy "$tmp/p_pol.csv" > /dev/null || { echo "FAIL: sim with a checkpoint"; fail=1; }
head -1 "$tmp/p_pol.csv" | grep -q "^env,episode,t_s,ac,in_0,in_1,.*,in_29,p_0,p_1,p_2,value,precision$" || { echo "FAIL: policy dump header"; fail=1; }
[ "$(wc -l < "$tmp/p_pol.csv")" -eq "$(wc -l < "$tmp/p_traj.csv")" ] || { echo "FAIL: policy dump rows != trajectory rows"; fail=1; }
awk -F, 'NR > 1 { s = $35 + $36 + $37; if (s < 0.999 || s > 1.001) bad = 1 } END { exit bad }' "$tmp/p_pol.csv" \
  || { echo "FAIL: probabilities do not sum to 1"; fail=1; }
"$bin" eval --policy "$tmp/run/ckpt_last.bin" --episodes 4 --json > "$tmp/eval.json" || fail=1
for k in mean_goals std_goals median_goals mean_delay_s los_pairs; do
  grep -q "\"$k\"" "$tmp/eval.json" || { echo "FAIL: eval --json lacks $k"; fail=1; }
done
"$bin" export "$tmp/run/ckpt_last.bin" -o "$tmp/p.safetensors" > /dev/null || { echo "FAIL: export"; fail=1; }

# a full disk: training into a 3 MB tmpfs (root only) stops with the path and ENOSPC, exit 1,
# leaves no temporary file and keeps the last good checkpoint loadable
mkdir -p "$tmp/small"
if mount -t tmpfs -o size=3m tmpfs "$tmp/small" 2>/dev/null; then
  expect 1 "No space left on device" -- "$bin" train --scenario case2 --envs 8 --iterations 200 $quick_select --out "$tmp/small/run"
  ls "$tmp/small/run" | grep -q "tmp" && { echo "FAIL: temporary file left on the full disk"; fail=1; }
  "$bin" eval --policy "$tmp/small/run/ckpt_last.bin" --episodes 2 --no-baselines > /dev/null \
    || { echo "FAIL: the last good checkpoint on the full disk does not load"; fail=1; }
  umount "$tmp/small"
else
  echo "note: cannot mount a tmpfs here (not root); full-disk check skipped"
fi

touch "$tmp/afile"
expect 1 "$tmp/afile: cannot create the run directory (Not a directory)" -- "$bin" train --scenario case2 --iterations 1 --out "$tmp/afile"

# the bench reports every figure in one run (a tiny run: keys and sanity, not speed)
"$bin" bench --envs 16 --steps 5 --reps 1 --batch 512 --train-iterations 2 --safety-envs 32 --dense-envs 8 \
  --dense-warmup 10 --dense-steps 5 --json > "$tmp/bench.json" \
  || { echo "FAIL: bench"; fail=1; }
for k in step_simd_agent_steps_per_s step_scalar_agent_steps_per_s inference_samples_per_s_eigen \
         inference_samples_per_s_fp32 inference_samples_per_s_bf16 update_samples_per_s_eigen update_samples_per_s_fp32 \
         update_samples_per_s_bf16 inference_samples_per_s update_samples_per_s train_agent_steps_per_s; do
  # bf16 figures are null exactly where oneDNN has no bf16 matmul (an AVX2 CPU: bf16_runs false)
  python3 -c "
import json, sys
j = json.load(open(sys.argv[1])); v = j[sys.argv[2]]
sys.exit(0 if (v is None and sys.argv[2].endswith('bf16') and not j['bf16_runs']) or (v is not None and v > 0) else 1)" \
    "$tmp/bench.json" "$k" || { echo "FAIL: bench --json: $k missing or not positive"; fail=1; }
done
for k in rule_episodes_per_s rule_agent_steps_per_s policy_episodes_per_s policy_agent_steps_per_s; do
  python3 -c "import json,sys; v=json.load(open(sys.argv[1]))['safety'][sys.argv[2]]; sys.exit(0 if v > 0 else 1)" "$tmp/bench.json" "$k" \
    || { echo "FAIL: bench --json: safety.$k missing or not positive"; fail=1; }
done

# scenario generate: a valid file, the same for the same seed, named errors for bad families
"$bin" scenario generate --seed 11 -o "$tmp/g11.json" || { echo "FAIL: scenario generate"; fail=1; }
expect 0 "ok: scenario \"generated-11\"" -- "$bin" scenario check "$tmp/g11.json"
"$bin" scenario generate --seed 11 | cmp -s - "$tmp/g11.json" || { echo "FAIL: generate: same seed, other sector"; fail=1; }
expect 0 "ok: scenario \"generated-3\", 4 routes" -- bash -c "\"$bin\" scenario generate --seed 3 --routes 4 > \"$tmp/g4.json\" && \"$bin\" scenario check \"$tmp/g4.json\""
expect 2 "--routes: expected N or LO-HI" -- "$bin" scenario generate --routes 5-2
printf '{"merge_angle_deg": [20, 170]}' > "$tmp/fam.json"
expect 2 "$tmp/fam.json: merge_angle_deg[1]: expected a number in [5, 90], got 170" -- "$bin" scenario generate --family "$tmp/fam.json"

# capacity: rule and hold on case2, JSON of the documented shape; hold loses separation as the
# traffic gets denser (case2 is a merge: in-trail spacing shrinks with the gaps), the rule keeps it
"$bin" capacity --scenario case2 --baseline hold --baseline rule --scales 1,0.6,0.4 --episodes 40 --json \
  -o "$tmp/cap.svg" > "$tmp/cap.json" || { echo "FAIL: capacity"; fail=1; }
python3 - "$tmp/cap.json" <<'PY' || { echo "FAIL: capacity JSON"; fail=1; }
import json, sys
hold, rule = json.load(open(sys.argv[1]))
assert hold["controller"] == "hold" and rule["controller"] == "rule"
for c in (hold, rule):
    rates = [p["arrivals_per_hour"] for p in c["points"]]
    assert rates == sorted(rates) and abs(rates[0] - 24.0) < 1e-9, rates  # 2 routes x 3600 / 300 s
    assert set(c["points"][0]) == {"scale", "arrivals_per_hour", "mean_goals", "resolution_rate", "los_pairs", "mean_delay_s", "cost"}
    assert set(c["points"][0]["cost"]) == {"fuel_kg", "advisories", "early_s", "late_s"}
res = [p["resolution_rate"] for p in hold["points"]]
assert all(a >= b for a, b in zip(res, res[1:])) and res[-1] < res[0], res
assert hold["capacity_per_hour"] == 0 and rule["capacity_per_hour"] >= 40, (hold, rule)
PY
grep -q "<svg" "$tmp/cap.svg" || { echo "FAIL: capacity SVG"; fail=1; }
expect 2 "--scales: expected comma-separated numbers in (0, 100], got \"x\"" -- "$bin" capacity --scenario case2 --baseline rule --scales 1,x
expect 2 "expected --policy CKPT or --baseline" -- "$bin" capacity --scenario case2

# the uncertain world: bad blocks and options exit 2 naming the field; robustness sweeps one factor
# at a time, its JSON as documented, its first point of a sweep from 0 equal to the exact world
printf '{"routes": [{"waypoints": [[0, 0], [50, 0]]}], "uncertainty": {"ignore": 1.5}}' > "$tmp/unc.json"
expect 2 "$tmp/unc.json: uncertainty.ignore: expected a number in [0, 1], got 1.5" -- "$bin" scenario check "$tmp/unc.json"
expect 2 "--uncertainty: uncertainty.wind_max_kt: expected a wind below the slowest TAS" -- "$bin" sim --envs 1 --episodes 1 --uncertainty '{"wind_max_kt": 300}'
expect 2 "--uncertainty: expected a JSON object or a named level (exact, realistic), got \"stormy\"" -- "$bin" sim --envs 1 --episodes 1 --uncertainty stormy
expect 2 "--uncertainty: uncertainty.response_s[1]: expected hi >= lo (18), got 6" -- "$bin" sim --envs 1 --episodes 1 --uncertainty '{"response_s": [18, 6]}'

# mixed fleets and the cost of a flight (issue 29): bad tables exit 2 naming file and field; every
# command that prints metrics prints fuel, advisories and early/late
printf '{"routes": [{"waypoints": [[0, 0], [50, 0]], "mix": {"A320": 0.5, "B999": 0.5}}]}' > "$tmp/mix.json"
expect 2 "$tmp/mix.json: routes[0].mix.B999: unknown type" -- "$bin" scenario check "$tmp/mix.json"
printf '{"types": {"X1": {"class": "jet", "cas_min_kt": 150, "cas_max_kt": 140, "cruise_cas_kt": 145, "accel_kt_s": 1, "fuel": null}}, "routes": [{"waypoints": [[0, 0], [50, 0]], "mix": {"X1": 1}}]}' > "$tmp/type.json"
expect 2 "$tmp/type.json: types.X1.cas_max_kt: expected more than cas_min_kt (150), got 140" -- "$bin" scenario check "$tmp/type.json"
expect 0 "type MRD: 0.1 nm minimum" -- "$bin" scenario check uam
expect 0 "fuel / aircraft [kg]" -- "$bin" sim --scenario case1-mixed --envs 4 --episodes 1
expect 0 "late p95 [s]" -- "$bin" sim --scenario case2 --envs 4 --episodes 1
printf '{"flight_level": 10, "separation_nm": 0.1, "routes": [{"waypoints": [[0, 0], [3, 0]], "mix": {"MRD": 1}}]}' > "$tmp/drones.json"
expect 0 '"mean_fuel_kg": null' -- "$bin" sim --scenario "$tmp/drones.json" --envs 2 --episodes 1 --json
expect 0 '"advisories":' -- "$bin" capacity --scenario case1-mixed --baseline rule --scales 1 --episodes 4 --json
expect 2 "--sweep ignore: uncertainty.ignore: expected a number, lo:hi or true/false, got \"x\"" -- "$bin" robustness --scenario case2 --baseline rule --sweep ignore=0,x
expect 2 "--sweep: expected KEY=v1,v2,..." -- "$bin" robustness --scenario case2 --baseline rule --sweep ignore
expect 2 "--sweep gusts: uncertainty.gusts: unknown field" -- "$bin" robustness --scenario case2 --baseline rule --sweep gusts=1
"$bin" robustness --scenario case2 --baseline rule --baseline hold --episodes 24 --seed 3 --sweep position_sigma_nm=0,1 \
  --sweep uncooperative=0,0.5 --json -o "$tmp/rob.svg" > "$tmp/rob.json" || { echo "FAIL: robustness"; fail=1; }
"$bin" sim --scenario case2 --policy rule --envs 24 --episodes 1 --seed 3 --json > "$tmp/rob-exact.json" || fail=1
python3 - "$tmp/rob.json" "$tmp/rob-exact.json" <<'PY' || { echo "FAIL: robustness JSON"; fail=1; }
import json, sys
rows = json.load(open(sys.argv[1]))
exact = json.load(open(sys.argv[2]))["controllers"]["rule"]
assert [(r["controller"], r["factor"]) for r in rows] == [("rule", "position_sigma_nm"), ("rule", "uncooperative"),
                                                           ("hold", "position_sigma_nm"), ("hold", "uncooperative")], rows
for r in rows:
    assert r["world"] == "exact" and [p["value"] for p in r["points"]] in ([0, 1], [0, 0.5]), r
    assert set(r["points"][0]) == {"value", "resolution_rate", "mean_goals", "los_pairs", "conflicted", "mean_delay_s", "cost"}
rule_pos = rows[0]["points"]
assert rule_pos[0]["mean_goals"] == exact["mean_goals"] and rule_pos[0]["los_pairs"] == exact["los_pairs"], (rule_pos, exact)
# half the aircraft uncooperative costs the rule separations; hold is the same whatever pilots do
assert rows[1]["points"][1]["los_pairs"] > rows[1]["points"][0]["los_pairs"], rows[1]
strip = lambda p: {k: v for k, v in p.items() if k != "value"}
assert strip(rows[3]["points"][0]) == strip(rows[3]["points"][1]), rows[3]
PY
grep -q "<svg" "$tmp/rob.svg" || { echo "FAIL: robustness SVG"; fail=1; }
# the same seed gives the same uncertain episode on any thread count and either step
"$bin" sim --scenario case1 --policy rule --envs 5 --episodes 1 --seed 8 --uncertainty realistic --dump "$tmp/u1.csv" > /dev/null || fail=1
"$bin" sim --scenario case1 --policy rule --envs 5 --episodes 1 --seed 8 --uncertainty realistic --dump "$tmp/u2.csv" --threads 1 --impl scalar > /dev/null || fail=1
cmp -s "$tmp/u1.csv" "$tmp/u2.csv" || { echo "FAIL: uncertain world: same seed, different dump"; fail=1; }
expect 0 "world: uncertainty {" -- "$bin" capacity --scenario case2 --baseline hold --scales 1 --episodes 4 --uncertainty realistic

# a training config's seed is the seed trained (a --seed flag given overrides it)
printf '{"seed": 5, "envs": 16, "iterations": 1, "select_every": 1, "select_episodes": 4, "confirm_episodes": 0}' > "$tmp/seed5.json"
"$bin" train --scenario case2 --config "$tmp/seed5.json" --out "$tmp/seed5" > /dev/null 2>&1 || { echo "FAIL: train seed 5"; fail=1; }
grep -q '"seed": 5' "$tmp/seed5/config.json" || { echo "FAIL: a config with seed 5 did not train seed 5"; fail=1; }
"$bin" train --scenario case2 --config "$tmp/seed5.json" --seed 6 --out "$tmp/seed6" > /dev/null 2>&1 || { echo "FAIL: train seed 6"; fail=1; }
grep -q '"seed": 6' "$tmp/seed6/config.json" || { echo "FAIL: --seed 6 did not override the config's seed"; fail=1; }

# safety: bad options exit 2 naming the option; a run's tally, its page, its worst encounter replayable
expect 2 "--episodes: expected 1 to 2^40, got 0" -- "$bin" safety --baseline rule --episodes 0
expect 2 "--nmac-nm: expected 0 to the separation minimum (3 nm), got 4" -- "$bin" safety --baseline rule --episodes 5 --nmac-nm 4
expect 2 "--nmac-nm: expected 0 to the separation minimum (3 nm), got -1" -- "$bin" safety --baseline rule --episodes 5 --nmac-nm -1
expect 2 "--worst: expected 0 or more, got -2" -- "$bin" safety --baseline rule --episodes 5 --worst -2
expect 2 "--shield: unknown shield \"magic\" (expected rule or cpa)" -- "$bin" safety --baseline rule --episodes 5 --shield magic
expect 2 "--shield: unknown shield \"magic\"" -- "$bin" sim --envs 1 --episodes 1 --shield magic
"$bin" safety --scenario case1-dense --baseline hold --episodes 40 --envs 16 --seed 5 --worst 3 --json -o "$tmp/safety.html" > "$tmp/safety.json" \
  || { echo "FAIL: safety"; fail=1; }
grep -q "<h1>hold on case1-dense</h1>" "$tmp/safety.html" || { echo "FAIL: safety page"; fail=1; }
python3 - "$tmp/safety.json" <<'PY' || { echo "FAIL: safety JSON"; fail=1; }
import json, sys
j = json.load(open(sys.argv[1]))
assert j["episodes"] == 40 and j["complete"] and j["flights"] == 40 * 30, j
assert j["los"]["count"] > 0 and j["los"]["per_flight_95"][0] > 0, j["los"]
assert j["nmac"]["count"] <= j["los"]["count"]
lo, hi = j["los"]["per_flight_hour_95"]
assert lo < j["los"]["per_flight_hour"] < hi
assert len(j["worst"]) == 3 and j["worst"][0]["closest_nm"] <= j["worst"][2]["closest_nm"]
assert "--instance" in j["worst"][0]["render"] and "--baseline hold" in j["worst"][0]["render"]
assert sum(j["closest_approach_histogram"]["pairs"]) >= j["los"]["count"]
w = j["worst"][0]
open(sys.argv[1] + ".render", "w").write(f'{w["instance"]} {w["episode"]}')
PY
read -r inst ep < "$tmp/safety.json.render"
"$bin" render --scenario case1-dense --baseline hold --seed 5 --instance "$inst" --episode "$ep" -o "$tmp/worst.html" > /dev/null \
  || { echo "FAIL: render the worst encounter"; fail=1; }
grep -q "<html" "$tmp/worst.html" || { echo "FAIL: worst encounter page"; fail=1; }
# Ctrl-C in the middle: the partial tally is printed and written, exit 130
"$bin" safety --scenario case1 --baseline rule --episodes 100000000 --envs 64 -o "$tmp/partial.json" > "$tmp/partial.out" 2>&1 &
pid=$!
sleep 3
kill -INT $pid
wait $pid; rc=$?
[ $rc -eq 130 ] || { echo "FAIL: safety after SIGINT exited $rc, want 130"; fail=1; }
grep -q "stopped: partial tally" "$tmp/partial.out" || { echo "FAIL: safety partial tally not printed"; fail=1; }
python3 -c "import json,sys; j=json.load(open(sys.argv[1])); assert not j['complete'] and j['episodes'] > 0" "$tmp/partial.json" \
  || { echo "FAIL: partial safety file"; fail=1; }
expect 0 "shield interventions" -- "$bin" sim --scenario case1 --policy rule --envs 4 --episodes 1 --shield rule

# ceiling: the pairs no controller can avoid; every checked controller loses them (exit 0), bad input exit 2
"$bin" ceiling --scenario case1-dense --uncertainty '{"uncooperative": 0.3}' --episodes 24 --seed 7 --check rule --check random \
  --json > "$tmp/ceiling.json" || { echo "FAIL: ceiling"; fail=1; }
python3 - "$tmp/ceiling.json" <<'PY' || { echo "FAIL: ceiling JSON"; fail=1; }
import json, sys
d = json.load(open(sys.argv[1]))
n = sum(d["unavoidable_pairs"].values())
assert d["flights"] == 24 * 30 and n > 0, d
assert d["resolution_ceiling"] == 1 - d["unavoidable_aircraft"] / d["flights"], d
for c in d["checks"]:
    assert c["unavoidable_avoided"] == 0 and c["unavoidable_lost"] == n and c["episodes_not_compared"] == 0, c
    assert c["resolution_rate"] <= d["resolution_ceiling"], c
PY
expect 2 "--episodes: Value 0 not in range" -- "$bin" ceiling --scenario case1 --episodes 0
printf '{"name": "rm", "on_conflict": "remove", "routes": [{"name": "A", "waypoints": [[0, 0], [50, 0]], "arrival": {"choice_s": [200]}}]}' > "$tmp/remove.json"
expect 2 'ceiling: rm has on_conflict "remove"' -- "$bin" ceiling --scenario "$tmp/remove.json"

# precedence: preset < experiment file < --set < flags; unknown keys refused naming them; both limits kept
printf '{"preset": "timing", "envs": 16, "iterations": 1, "select_every": 1, "select_episodes": 4, "confirm_episodes": 0}' > "$tmp/exp.json"
"$bin" train --scenario case2 --experiment "$tmp/exp.json" --set envs=32 --set encoder=paper --out "$tmp/exp1" > /dev/null 2>&1 \
  || { echo "FAIL: train --experiment --set"; fail=1; }
python3 - "$tmp/exp1/config.json" "$tmp/exp1/version.txt" <<'PY' || { echo "FAIL: experiment precedence"; fail=1; }
import json, sys
c = json.load(open(sys.argv[1]))
# the file's preset (timing) set observation and precision; --set overrode envs and the encoder
assert c["preset"] == "timing" and c["scenario_patch"]["observation"] == "timing" and c["scenario_patch"]["neighbours"] == 8, c
assert c["envs"] == 32 and c["encoder"] == "paper", c
assert c["iterations"] == 1 and c["max_minutes"] == 15, c  # the file gave iterations, the preset's clock stays
assert open(sys.argv[2]).read().strip() != ""
PY
"$bin" train --scenario case2 --experiment "$tmp/exp.json" --set envs=32 --envs 48 --preset mlp --out "$tmp/exp2" > /dev/null 2>&1 \
  || { echo "FAIL: train flags over --set"; fail=1; }
python3 -c "import json,sys; c=json.load(open(sys.argv[1])); assert c['envs'] == 48 and c['preset'] == 'mlp' and c['scenario_patch'] == {}, c" \
  "$tmp/exp2/config.json" || { echo "FAIL: a flag given must override --set and the file's preset"; fail=1; }
"$bin" train --scenario case2 --envs 16 --iterations 1 --set select_every=1 --set select_episodes=4 --set confirm_episodes=0 --out "$tmp/exp3" > /dev/null 2>&1 \
  || { echo "FAIL: train --iterations alone"; fail=1; }
python3 -c "import json,sys; c=json.load(open(sys.argv[1])); assert c['iterations'] == 1 and c['max_minutes'] == 0, c" \
  "$tmp/exp3/config.json" || { echo "FAIL: --iterations alone must lift the preset's clock"; fail=1; }
expect 2 "--set bogus: bogus: unknown field" -- "$bin" train --scenario case2 --set bogus=1 --out "$tmp/exp4"
expect 2 "--set: expected KEY=VALUE, got \"envs\"" -- "$bin" train --scenario case2 --set envs --out "$tmp/exp4"
expect 2 "--set envs: envs: expected a number" -- "$bin" train --scenario case2 --set envs=many --out "$tmp/exp4"
expect 2 "expected at least one limit" -- "$bin" train --scenario case2 --iterations 0 --max-minutes 0 --out "$tmp/exp4"
[ -e "$tmp/exp4" ] && { echo "FAIL: a refused training left a run directory"; fail=1; }

# keep_every keeps the policy of every evaluation; tools/reselect.py replays the selection over them
# under another select_weight and picks what a run trained with that weight keeps as its best
sel=(--preset mlp --scenario case2 --envs 8 --iterations 8 --max-minutes 0 --threads 2 --set horizon=16
     --set select_every=2 --set select_episodes=4 --set confirm_episodes=4 --set select_tiebreak=fuel)
"$bin" train "${sel[@]}" --set keep_every=2 --out "$tmp/keep" > /dev/null || { echo "FAIL: keep_every run"; fail=1; }
"$bin" train "${sel[@]}" --set select_weight=0.05 --out "$tmp/w" > /dev/null || { echo "FAIL: select_weight run"; fail=1; }
[ "$(ls "$tmp"/keep/ckpt_[0-9]*.bin | wc -l)" -eq 4 ] || { echo "FAIL: keep_every 2 of 8 iterations: 4 policies"; fail=1; }
best_it() { "$bin" eval --policy "$1" --episodes 1 --no-baselines | grep -o 'iteration [0-9]*' | head -1; }
for w in 0:keep 0.05:w; do
  line=$(python3 "$src/tools/reselect.py" "$tmp/keep" --weights "${w%%:*}" --bin "$bin")
  got=$(grep -o 'iteration [0-9]*' <<< "$line")
  want=$(best_it "$tmp/${w#*:}/ckpt_best.bin")
  [ -n "$got" ] && [ "$got" = "$want" ] || { echo "FAIL: reselect weight ${w%%:*}: '$got', the trainer kept '$want'"; fail=1; }
  # the policy file it names is that iteration's
  pol=$(grep -o 'policy [^ ]*' <<< "$line" | cut -d' ' -f2)
  [ "$(best_it "$pol")" = "$want" ] || { echo "FAIL: reselect names '$pol', not the policy of $want"; fail=1; }
done

[ $fail -eq 0 ] && echo "cli: all checks passed"
exit $fail
