#!/usr/bin/env bash
# Per-phase wall time of a training run, from its metrics.csv (columns rollout_s, update_s, eval_s,
# save_s; the rest of elapsed_s is logging, progress and the loop itself):
#   tools/profile.sh runs/NAME
set -euo pipefail
run="${1:?usage: $0 RUN_DIR}"
csv="$run/metrics.csv"
[ -f "$csv" ] || { echo "error: $csv: no such file" >&2; exit 1; }
awk -F, '
NR == 1 { for (i = 1; i <= NF; ++i) col[$i] = i; next }
{ for (p in want) sum[p] += $col[p]; last = $col["elapsed_s"]; it = $col["iteration"]; steps = $col["agent_steps"] }
BEGIN { want["rollout_s"]; want["update_s"]; want["eval_s"]; want["save_s"] }
END {
  printf "| phase | seconds | share |\n|---|---|---|\n"
  n = split("rollout_s update_s eval_s save_s", order, " ")
  names["rollout_s"] = "rollout (simulator + inference + bookkeeping)"; names["update_s"] = "update (GAE, shuffle, epochs)"
  names["eval_s"] = "evaluation + confirmation"; names["save_s"] = "logs + checkpoint"
  other = last
  for (k = 1; k <= n; ++k) { p = order[k]; printf "| %s | %.1f | %.1f %% |\n", names[p], sum[p], 100 * sum[p] / last; other -= sum[p] }
  printf "| other (loop, progress) | %.1f | %.1f %% |\n| **total** (%d iterations, %.2f M agent-steps/s) | %.1f | |\n", other, 100 * other / last, it, steps / last / 1e6, last
}' "$csv"
