#!/usr/bin/env bash
# MPI data parallelism on loopback (2 ranks): bitwise equality with one process for any
# ranks x threads, resume across rank counts, eval, capacity and safety spread over ranks, a stop signal
# on one rank, a killed rank.
set -u
B=$1
. "$(dirname "$0")/lib.sh"
fail=0
d=$(mktemp -d)
trap 'rm -rf "$d"' EXIT
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1  # CI runs as root
# loopback only; a container has no high-speed network to probe
export OMPI_MCA_btl=self,vader,tcp OMPI_MCA_btl_tcp_if_include=lo OMPI_MCA_oob_tcp_if_include=lo
M=(mpirun --oversubscribe --bind-to none -np 2)
echo '{"horizon": 32, "select_every": 3, "select_episodes": 32, "confirm_episodes": 32}' >"$d/c.json"
echo '{"horizon": 32, "select_every": 1000, "save_every": 1}' >"$d/every.json"
T=(train --scenario case2 --envs 48 --seed 5 --config "$d/c.json")
# the weights, as exported (no run metadata), and the logged columns that are not clocks
weights() { "$B" export "$1/ckpt_last.bin" -o "$1/w.safetensors" >/dev/null && md5sum <"$1/w.safetensors"; }
logged() { cut -d, -f1,3,5-22 "$1/metrics.csv" | md5sum; }

run() {  # run DIR -- command: must succeed
  local dir=$1; shift 2
  if ! "$@" --out "$dir" >"$dir.log" 2>&1; then echo "FAIL: $* -> rc $?"; tail -c 600 "$dir.log"; fail=1; fi
}
run "$d/t1" -- "$B" "${T[@]}" --iterations 5 --threads 1
run "$d/t2" -- "$B" "${T[@]}" --iterations 5 --threads 2
run "$d/r2" -- "${M[@]}" "$B" "${T[@]}" --iterations 5 --threads 1
# 3 ranks own blocks of 3, 3, 2 shards: not subtrees of the reduction tree, so every shard's partial
# is gathered (learner.hpp); the same bits
run "$d/r3" -- mpirun --oversubscribe --bind-to none -np 3 "$B" "${T[@]}" --iterations 5 --threads 1
grep -q "2 ranks x 1 threads, 8 shards" "$d/r2.log" || { echo "FAIL: the MPI run's banner: $(head -1 "$d/r2.log")"; fail=1; }
w1=$(weights "$d/t1")
for r in t2 r2 r3; do
  [ "$(weights "$d/$r")" = "$w1" ] || { echo "FAIL: weights of $r differ from --threads 1"; fail=1; }
  [ "$(logged "$d/$r")" = "$(logged "$d/t1")" ] || { echo "FAIL: metrics.csv of $r differs from --threads 1"; fail=1; }
done
cmp -s "$d/t1/episodes.csv" "$d/r2/episodes.csv" || { echo "FAIL: episodes.csv differs under MPI"; fail=1; }
# another shard count is another (valid) reduction: the weights differ
run "$d/s4" -- "$B" "${T[@]}" --iterations 5 --threads 2 --shards 4
[ "$(weights "$d/s4")" != "$w1" ] || { echo "FAIL: --shards 4 gave the weights of 8 shards"; fail=1; }

# resume: 3 iterations on 2 ranks, then 2 more in one process (and the other way): = 5 straight
run "$d/a" -- "${M[@]}" "$B" "${T[@]}" --iterations 3 --threads 1
run "$d/a" -- "$B" "${T[@]}" --iterations 5 --threads 2 --resume
run "$d/b" -- "$B" "${T[@]}" --iterations 3 --threads 1
run "$d/b" -- "${M[@]}" "$B" "${T[@]}" --iterations 5 --threads 1 --resume
for r in a b; do
  [ "$(weights "$d/$r")" = "$w1" ] || { echo "FAIL: resumed run $r differs from 5 straight iterations"; fail=1; }
done
expect 2 "resume with the same" -- "${M[@]}" "$B" "${T[@]}" --iterations 6 --threads 1 --shards 4 --out "$d/a" --resume

# eval and capacity: episodes spread over the ranks, the same numbers
E=(eval --policy "$d/t1/ckpt_last.bin" --scenario case2 --episodes 24 --seed 3 --json)
"$B" "${E[@]}" >"$d/e1.json" 2>/dev/null
"${M[@]}" "$B" "${E[@]}" --threads 1 >"$d/e2.json" 2>/dev/null
[ -s "$d/e1.json" ] && cmp -s "$d/e1.json" "$d/e2.json" || { echo "FAIL: eval under MPI differs"; diff "$d/e1.json" "$d/e2.json" | head; fail=1; }
C=(capacity --scenario case2 --baseline rule --scales 1,0.6 --episodes 12 --seed 3 --json)
"$B" "${C[@]}" >"$d/c1.json" 2>/dev/null
"${M[@]}" "$B" "${C[@]}" --threads 1 >"$d/c2.json" 2>/dev/null
[ -s "$d/c1.json" ] && cmp -s "$d/c1.json" "$d/c2.json" || { echo "FAIL: capacity under MPI differs"; fail=1; }
# safety: each rank streams its block of the instances (uneven quotas: 40 episodes over 16); the
# tallies, the shield's counts and the worst encounters are one process's (flight hours to rounding)
S=(safety --scenario case2 --policy "$d/t1/ckpt_last.bin" --shield rule --episodes 40 --envs 16 --seed 3 --worst 5 --json)
"$B" "${S[@]}" >"$d/s1.json" 2>/dev/null
"${M[@]}" "$B" "${S[@]}" --threads 1 >"$d/s2.json" 2>/dev/null
mpirun --oversubscribe --bind-to none -np 3 "$B" "${S[@]}" --threads 1 >"$d/s3.json" 2>/dev/null
for r in s2 s3; do
  python3 - "$d/s1.json" "$d/$r.json" <<'PY' || { echo "FAIL: safety under MPI ($r) differs from one process"; fail=1; }
import json, sys
a, b = (json.load(open(f)) for f in sys.argv[1:])
for k in ("wall_s", "episodes_per_s"):
    a.pop(k), b.pop(k)
ha, hb = a.pop("flight_hours"), b.pop("flight_hours")
for e in ("los", "nmac"):
    for x in (a, b):
        x[e] = x[e]["count"]
assert a["episodes"] == 40 and a["shield_interventions"] > 0, a
assert abs(ha - hb) <= 1e-9 * ha and a == b, (a, b)
PY
done

# the pids of the ranks of the mpirun started last (its children)
ranks() { pgrep -P "$1" -f "airlane train"; }
wait_for() { for _ in $(seq 1 600); do [ -e "$1" ] && return 0; sleep 0.1; done; return 1; }

# SIGTERM to one rank: every rank stops at the end of the iteration, rank 0 saves once, resumable
"${M[@]}" "$B" "${T[@]}" --max-minutes 5 --threads 1 --out "$d/sig" >"$d/sig.log" 2>&1 &
mp=$!
wait_for "$d/sig/config.json" || { echo "FAIL: the MPI run did not start"; fail=1; }
sleep 2
kill -TERM "$(ranks $mp | tail -1)"
t0=$(date +%s); wait $mp; rc=$?; t1=$(date +%s)
[ "$rc" -ne 0 ] && [ $((t1 - t0)) -le 20 ] || { echo "FAIL: SIGTERM on one rank: mpirun rc $rc after $((t1 - t0)) s"; fail=1; }
grep -q "terminated: saved" "$d/sig.log" || { echo "FAIL: no save message: $(tail -c 300 "$d/sig.log")"; fail=1; }
[ "$(grep -c "terminated: saved" "$d/sig.log")" -eq 1 ] || { echo "FAIL: saved more than once"; fail=1; }
"$B" export "$d/sig/ckpt_last.bin" -o "$d/sig.st" >/dev/null 2>&1 || { echo "FAIL: the checkpoint saved on SIGTERM"; fail=1; }

# a rank killed outright: mpirun ends the others within seconds (no hang) and says which; the last
# checkpoint stays whole
"${M[@]}" "$B" train --scenario case2 --envs 48 --seed 5 --config "$d/every.json" --max-minutes 5 --threads 1 --out "$d/kill" >"$d/kill.log" 2>&1 &
mp=$!
wait_for "$d/kill/ckpt_last.bin" || { echo "FAIL: no checkpoint before the kill"; fail=1; }
kill -KILL "$(ranks $mp | tail -1)"
t0=$(date +%s); wait $mp; rc=$?; t1=$(date +%s)
[ "$rc" -ne 0 ] && [ $((t1 - t0)) -le 15 ] || { echo "FAIL: killed rank: mpirun rc $rc after $((t1 - t0)) s"; fail=1; }
grep -qi "signal 9\|killed" "$d/kill.log" || { echo "FAIL: no message naming the killed rank: $(tail -c 300 "$d/kill.log")"; fail=1; }
"$B" export "$d/kill/ckpt_last.bin" -o "$d/kill.st" >/dev/null 2>&1 || { echo "FAIL: checkpoint broken by the kill"; fail=1; }
pgrep -f "out $d/kill" >/dev/null && { echo "FAIL: ranks left running"; pkill -9 -f "out $d/kill"; fail=1; }

[ $fail -eq 0 ] && echo "mpi: all checks passed"
exit $fail
