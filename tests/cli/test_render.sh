#!/usr/bin/env bash
# the replay viewer in real headless Chromium, and the learning-curve SVG
set -u
bin="$1"
src="$2"
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
fail=0
chrome() {
  timeout 120 chromium --headless --no-sandbox --disable-gpu --no-first-run --disable-background-networking \
    --disable-component-update --disable-sync --disable-quic --user-data-dir="$tmp/profile$RANDOM" "$@" 2>/dev/null
}

"$bin" render --scenario case1 --baseline rule --seed 3 -o "$tmp/ep.html" > /dev/null || { echo "FAIL: render"; exit 1; }
grep -q "<script src" "$tmp/ep.html" && { echo "FAIL: external script"; fail=1; }
grep -qi "https\?://" "$tmp/ep.html" && { echo "FAIL: the page refers to the network"; fail=1; }

# a few seconds of playback at 60x, then a screenshot that must show routes and aircraft
chrome --window-size=1280,800 --virtual-time-budget=4000 --screenshot="$tmp/shot.png" "file://$tmp/ep.html" > /dev/null
python3 "$src/tests/cli/png_check.py" "$tmp/shot.png" || { echo "FAIL: screenshot"; fail=1; }

# the aircraft drawn at time T equal the simulator's: those acting in the step that starts at T
"$bin" sim --scenario case1 --envs 1 --episodes 1 --policy rule --seed 3 --dump "$tmp/traj.csv" > /dev/null
for T in 0 600 1500 2400 3000; do
  drawn=$(chrome --dump-dom "file://$tmp/ep.html#t=$T" | grep -o 'data-aircraft="[0-9]*"' | grep -o '[0-9]*')
  want=$(awk -F, -v t=$((T + 12)) 'NR > 1 && $3 == t' "$tmp/traj.csv" | wc -l)
  if [ "$drawn" != "$want" ]; then echo "FAIL: t=$T drawn '$drawn', simulator $want"; fail=1; fi
done

# a user scenario file renders too
"$bin" render --scenario "$src/scenarios/case3.json" --baseline hold --seed 1 -o "$tmp/c3.html" > /dev/null || { echo "FAIL: render case3"; fail=1; }

# learning curves: valid XML, one path per series with as many points as rows
"$bin" train --scenario case2 --envs 8 --iterations 9 --out "$tmp/runA" > /dev/null || { echo "FAIL: train A"; fail=1; }
"$bin" train --scenario case2 --envs 8 --iterations 8 --seed 2 --out "$tmp/runB" > /dev/null || { echo "FAIL: train B"; fail=1; }
"$bin" plot "$tmp/runA" "$tmp/runB" -o "$tmp/curve.svg" > /dev/null || { echo "FAIL: plot"; fail=1; }
python3 - "$tmp" <<'PY' || fail=1
import sys, xml.etree.ElementTree as ET
tmp = sys.argv[1]
ns = {"s": "http://www.w3.org/2000/svg"}
paths = [p for p in ET.parse(f"{tmp}/curve.svg").getroot().iter("{http://www.w3.org/2000/svg}path") if p.get("class") == "series"]
rows = lambda f: sum(1 for _ in open(f)) - 1
want = []
for run in ("runA", "runB"):
    want.append((run, rows(f"{tmp}/{run}/episodes.csv")))
for run in ("runA", "runB"):
    want.append((run, rows(f"{tmp}/{run}/metrics.csv")))
for run in ("runA", "runB"):
    want.append((run, rows(f"{tmp}/{run}/metrics.csv")))
assert len(paths) == 6, f"{len(paths)} series paths, want 6"
for p, (run, n) in zip(paths, want):
    d = p.get("d")
    points = d.count("L") + 1 if d else 0
    assert n > 0, f"{run}: no rows"
    assert p.get("data-name") == run and points == n, f"{run}: {points} points, {n} rows"
print("svg: 6 series, points match rows")
PY
[ $fail -eq 0 ] && echo "render/plot: all checks passed"
exit $fail
