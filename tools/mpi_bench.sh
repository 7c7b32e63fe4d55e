#!/usr/bin/env bash
# End-to-end training throughput, 2 MPI ranks x 1 thread vs 1 process x 2 threads, in one run (the
# same training: seed, instances, shards; the final weights are checked equal), plus the
# per-phase seconds of both:
#   tools/mpi_bench.sh [BUILD_DIR] [ITERATIONS] [SCENARIO]
set -euo pipefail
build=${1:-build}
iterations=${2:-40}
scenario=${3:-case1}
B="$build/airlane"
d=$(mktemp -d)
trap 'rm -rf "$d"' EXIT
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
T=(train --scenario "$scenario" --iterations "$iterations" --seed 1)
"$B" "${T[@]}" --threads 2 --out "$d/threads" >/dev/null
mpirun --oversubscribe --bind-to none -np 2 "$B" "${T[@]}" --threads 1 --out "$d/ranks" >/dev/null
rate() { awk -F, 'NR == 1 { for (i = 1; i <= NF; ++i) c[$i] = i; next }
  { s = $c["agent_steps"]; t = $c["elapsed_s"]; r += $c["rollout_s"]; u += $c["update_s"]; e += $c["eval_s"] }
  END { printf "{\"agent_steps_per_s\": %.0f, \"seconds\": %.2f, \"rollout_s\": %.2f, \"update_s\": %.2f, \"eval_s\": %.2f}", s / t, t, r, u, e }' "$1/metrics.csv"; }
same=false
"$B" export "$d/threads/ckpt_last.bin" -o "$d/a.st" >/dev/null
"$B" export "$d/ranks/ckpt_last.bin" -o "$d/b.st" >/dev/null
cmp -s "$d/a.st" "$d/b.st" && same=true
printf '{"scenario": "%s", "iterations": %s, "one_process_2_threads": %s, "two_ranks_1_thread": %s, "same_weights": %s}\n' \
  "$scenario" "$iterations" "$(rate "$d/threads")" "$(rate "$d/ranks")" "$same"
