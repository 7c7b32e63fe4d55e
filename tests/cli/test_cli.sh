#!/usr/bin/env bash
# the airlane command as a user meets it: exit codes, messages, the dump, determinism
set -u
bin="$1"
src="$2"
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
fail=0
expect() {  # expect RC PATTERN -- command...
  local rc=$1 pat=$2; shift 3
  out=$("$@" 2>&1); got=$?
  if [ "$got" -ne "$rc" ] || ! grep -qF -- "$pat" <<<"$out"; then
    echo "FAIL: $* -> rc $got (want $rc), output: $out (want: $pat)"; fail=1
  fi
}

# scenario check: good files, and bad ones with the file, field and what was expected; exit 2
expect 0 "ok: scenario \"case1\", 3 routes, 2 conflict points" -- "$bin" scenario check "$src/scenarios/case1.json"
expect 0 "M1 merge of R1 and R2 at (0.00, 0.00)" -- "$bin" scenario check case2
printf '{\n "routes": [\n  {"waypoints": [[0, 0], [1, 0]]},\n ]\n}\n' > "$tmp/comma.json"
expect 2 "$tmp/comma.json: parse error at line 4" -- "$bin" scenario check "$tmp/comma.json"
printf '{"routes": [{"waypoints": [[0, 0], [1, 0]], "arrival": {"choice_s": []}}]}' > "$tmp/empty.json"
expect 2 "$tmp/empty.json: routes[0].arrival.choice_s: expected a non-empty array of gaps in seconds" -- "$bin" scenario check "$tmp/empty.json"
expect 2 "/nonexistent.json: cannot open file" -- "$bin" scenario check /nonexistent.json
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

[ $fail -eq 0 ] && echo "cli: all checks passed"
exit $fail
