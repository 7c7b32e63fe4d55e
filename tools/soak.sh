#!/usr/bin/env bash
# Crash safety: a training killed with SIGKILL at random moments (checkpoint writes included) and
# resumed each time must end exactly where an uninterrupted run of the same iterations ends:
# policy and optimiser weights, Adam state and the whole simulator state bitwise equal, and
# metrics.csv with every iteration once.
#   tools/soak.sh [BUILD_DIR] [KILLS]      (default: build, 20)
set -euo pipefail
cd "$(dirname "$0")/.."
bin="${1:-build}/airlane"
kills="${2:-20}"
iters=300
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
args=(train --scenario case2 --envs 8 --seed 5 --threads 2 --iterations $iters)
# a checkpoint every iteration, so that kills often land in the middle of one
echo '{"save_every": 1, "select_every": 15, "select_episodes": 16, "confirm_episodes": 16}' > "$tmp/cfg.json"

"$bin" "${args[@]}" --config "$tmp/cfg.json" --out "$tmp/straight" > /dev/null

RANDOM=7
done_kills=0 resumes=0
while true; do
  resume=()
  [ -f "$tmp/soak/ckpt_last.bin" ] && resume=(--resume)
  "$bin" "${args[@]}" --config "$tmp/cfg.json" --out "$tmp/soak" "${resume[@]}" > /dev/null 2>&1 &
  pid=$!
  [ ${#resume[@]} -gt 0 ] && resumes=$((resumes + 1))
  if [ $done_kills -ge "$kills" ]; then
    wait $pid || { echo "FAIL: the final resumed run failed"; exit 1; }
    break
  fi
  sleep "0.$((RANDOM % 10))$((RANDOM % 10))"
  sleep $((RANDOM % 2))
  if kill -KILL $pid 2>/dev/null; then
    wait $pid 2>/dev/null || true
    done_kills=$((done_kills + 1))
  else
    wait $pid || true   # it finished before the kill: nothing left to interrupt
    break
  fi
done

python3 - "$tmp/straight/ckpt_last.bin" "$tmp/soak/ckpt_last.bin" "$tmp/soak/metrics.csv" $iters <<'PY'
import struct, sys
def sections(path):
    b = open(path, "rb").read()
    assert b[:8] == b"ALCKPT\r\n", path
    pos, out = 24, {}
    while pos < len(b):
        tag, n = struct.unpack_from("<IQ", b, pos)
        out[struct.pack("<I", tag).decode()] = b[pos + 12: pos + 12 + n]
        pos += 12 + n
    return out
a, b = sections(sys.argv[1]), sections(sys.argv[2])
bad = [k for k in ("PARM", "LIVE", "ADAM", "ENVS") if a[k] != b[k]]
its = [int(l.split(",")[0]) for l in open(sys.argv[3]).read().splitlines()[1:] if l]
want = list(range(1, int(sys.argv[4]) + 1))
if its != want:
    import collections; c = collections.Counter(its)
    print("FAIL: metrics.csv iterations: duplicated", [k for k, v in c.items() if v > 1], "missing", sorted(set(want) - set(its))); sys.exit(1)
if bad:
    print("FAIL: sections differ from the uninterrupted run:", bad); sys.exit(1)
print("equal: weights, optimiser and simulator state bitwise; metrics.csv has iterations 1..%d once each" % want[-1])
PY
ls "$tmp/soak" | grep -q "\.tmp\." && { echo "FAIL: a temporary file was left behind"; exit 1; }
echo "soak: $done_kills kills (SIGKILL), $resumes resumes, $iters iterations: passed"
