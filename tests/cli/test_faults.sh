#!/usr/bin/env bash
# Faults a user's machine produces (issue 14): a policy whose weights are NaN, full disks, read-only
# places, missing parents, directories as targets, SIGKILL while an output is written. Every case: a
# clear message naming the path (and the OS error), the documented exit code, no partial output and
# no temporary left behind. The mounts need root; without it those cases are skipped with a note.
set -u
bin="$1"
tmp=$(mktemp -d)
mounts=()
cleanup() { for m in "${mounts[@]}"; do umount "$m" 2>/dev/null; done; rm -rf "$tmp"; }
trap cleanup EXIT
fail=0
# shellcheck source=lib.sh
source "$(dirname "$0")/lib.sh"
no_temporaries() {  # no_temporaries DIR WHAT
  if ls -A "$1" | grep -q '\.tmp\.'; then echo "FAIL: $2: a temporary file was left in $1: $(ls -A "$1")"; fail=1; fi
}

echo '{"save_every": 1, "select_every": 1, "select_episodes": 2, "confirm_episodes": 0}' > "$tmp/cfg.json"
"$bin" train --preset mlp --scenario case2 --envs 8 --iterations 2 --config "$tmp/cfg.json" --out "$tmp/run" > /dev/null \
  || { echo "FAIL: training the checkpoint the faults use"; exit 1; }
ck="$tmp/run/ckpt_last.bin"

# a checkpoint whose weights are NaN (CRC fixed, so only the value is wrong): every command that
# flies or exports a policy refuses it, naming the tensor and element, exit 2
python3 - "$ck" "$tmp/nan.bin" <<'PY'
import struct, sys, zlib
d = bytearray(open(sys.argv[1], "rb").read())
pos = 24
while pos < len(d):
    tag, n = struct.unpack_from("<IQ", d, pos)
    if bytes(d[pos:pos + 4]) == b"PARM":
        struct.pack_into("<f", d, pos + 12 + 4 * 5, float("nan"))
    pos += 12 + n
struct.pack_into("<I", d, 12, zlib.crc32(bytes(d[24:])))
open(sys.argv[2], "wb").write(bytes(d))
PY
msg="$tmp/nan.bin: policy parameter 5 of encoder.weight is nan"
expect 2 "$msg" -- "$bin" sim --scenario case2 --envs 2 --episodes 1 --policy "$tmp/nan.bin"
expect 2 "$msg" -- "$bin" eval --policy "$tmp/nan.bin" --episodes 2
expect 2 "$msg" -- "$bin" capacity --scenario case2 --policy "$tmp/nan.bin" --episodes 2 --scales 1
expect 2 "$msg" -- "$bin" export "$tmp/nan.bin" -o "$tmp/nan.safetensors"
expect 2 "$msg" -- "$bin" render --scenario case2 --policy "$tmp/nan.bin" -o "$tmp/nan.html"
[ -e "$tmp/nan.safetensors" ] || [ -e "$tmp/nan.html" ] && { echo "FAIL: output written for a NaN policy"; fail=1; }

# missing parents and directories as targets, for every command that writes a file
for c in "export $ck" "render --scenario case2 --baseline rule" "plot $tmp/run" "capacity --scenario case2 --baseline hold --episodes 2 --scales 1" "scenario generate --seed 1"; do
  # shellcheck disable=SC2086
  expect 1 "$tmp/nodir/out: cannot create (No such file or directory)" -- "$bin" $c -o "$tmp/nodir/out"
  # shellcheck disable=SC2086
  expect 1 "$tmp/run: cannot write (Is a directory)" -- "$bin" $c -o "$tmp/run"
done

mkdir -p "$tmp/full" "$tmp/ro"
if mount -t tmpfs -o size=64k tmpfs "$tmp/full" 2>/dev/null; then
  mounts+=("$tmp/full")
  # a full disk: fill it to the last byte, then every writer reports the path and ENOSPC, exit 1
  mkdir "$tmp/full/run"
  dd if=/dev/zero of="$tmp/full/filler" bs=4k 2>/dev/null || true
  for c in "export $ck" "render --scenario case2 --baseline rule" "plot $tmp/run" "capacity --scenario case2 --baseline hold --episodes 2 --scales 1" "scenario generate --seed 1"; do
    # shellcheck disable=SC2086
    expect 1 "$tmp/full/out: write failed (No space left on device)" -- "$bin" $c -o "$tmp/full/out"
  done
  expect 1 "No space left on device" -- "$bin" sim --scenario case2 --envs 1 --episodes 1 --dump "$tmp/full/dump.csv"
  expect 1 "No space left on device" -- "$bin" train --scenario case2 --envs 8 --iterations 2 --out "$tmp/full/run"
  [ -e "$tmp/full/out" ] && { echo "FAIL: a partial output on the full disk"; fail=1; }
  no_temporaries "$tmp/full" "full disk"
  no_temporaries "$tmp/full/run" "full disk, training"
else
  echo "note: cannot mount a tmpfs here (not root); full-disk checks skipped"
fi
if mount -t tmpfs -o ro,size=8m tmpfs "$tmp/ro" 2>/dev/null; then
  mounts+=("$tmp/ro")
  # a read-only place: the run directory cannot be made, no file can be created
  expect 1 "$tmp/ro/run: cannot create the run directory (Read-only file system)" -- "$bin" train --scenario case2 --iterations 1 --out "$tmp/ro/run"
  expect 1 "$tmp/ro/p.safetensors: cannot create (Read-only file system)" -- "$bin" export "$ck" -o "$tmp/ro/p.safetensors"
  expect 1 "$tmp/ro/d.csv: cannot create (Read-only file system)" -- "$bin" sim --scenario case2 --envs 1 --episodes 1 --dump "$tmp/ro/d.csv"
  # an existing run directory made read-only afterwards: training stops at its first write
  mount -o remount,rw "$tmp/ro" && cp -r "$tmp/run" "$tmp/ro/run2" && mount -o remount,ro "$tmp/ro"
  expect 1 "Read-only file system" -- "$bin" train --preset mlp --scenario case2 --envs 8 --iterations 4 --config "$tmp/cfg.json" --out "$tmp/ro/run2" --resume
  cmp -s "$tmp/ro/run2/ckpt_last.bin" "$ck" || { echo "FAIL: the read-only run's checkpoint changed"; fail=1; }
else
  echo "note: cannot mount a tmpfs here (not root); read-only checks skipped"
fi

# SIGKILL while the outputs are computed and written: each target is afterwards either absent or a
# complete file (the SVG parses as XML, the safetensors header is whole); never half-written
RANDOM=3
for k in $(seq 1 8); do
  rm -f "$tmp/k.svg" "$tmp/k.safetensors"
  "$bin" capacity --scenario case2 --baseline rule --episodes 64 --scales 1,0.8,0.6 -o "$tmp/k.svg" > /dev/null 2>&1 &
  p1=$!
  "$bin" export "$ck" -o "$tmp/k.safetensors" > /dev/null 2>&1 &
  p2=$!
  sleep "0.$((RANDOM % 10))$((RANDOM % 10))"
  kill -KILL $p1 $p2 2>/dev/null
  wait $p1 $p2 2>/dev/null
  if [ -e "$tmp/k.svg" ]; then
    python3 -c "import sys, xml.dom.minidom as m; m.parse(sys.argv[1])" "$tmp/k.svg" 2>/dev/null \
      || { echo "FAIL: kill $k: a half-written SVG"; fail=1; }
  fi
  if [ -e "$tmp/k.safetensors" ]; then
    python3 - "$tmp/k.safetensors" <<'PY' || { echo "FAIL: kill $k: a half-written safetensors"; fail=1; }
import json, os, struct, sys
d = open(sys.argv[1], "rb").read()
n = struct.unpack_from("<Q", d)[0]
h = json.loads(d[8:8 + n])
end = max(v["data_offsets"][1] for k, v in h.items() if k != "__metadata__")
sys.exit(0 if len(d) == 8 + n + end else 1)
PY
  fi
done
exit $fail
