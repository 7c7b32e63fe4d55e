#!/usr/bin/env bash
# Fuzz one loader with libFuzzer (clang, ASan + UBSan):
#   tools/fuzz.sh TARGET SECONDS       TARGET: scenario | family | config | checkpoint | safetensors
# Builds build-fuzz (clang, -DAIRLANE_FUZZ=ON) if needed, starts from the committed seeds in
# fuzz/corpus/TARGET and grows a working corpus in build-fuzz/corpus-TARGET. A crash, leak,
# sanitizer report or an input slower than 1 s stops it with exit 1 and leaves the input in
# build-fuzz/artifacts-TARGET/; fix it and copy the input into fuzz/corpus/TARGET (CI replays it).
# The last line says how many inputs ran and the coverage reached.
set -euo pipefail
cd "$(dirname "$0")/.."
target="${1:?usage: tools/fuzz.sh scenario|family|config|checkpoint|safetensors SECONDS}"
seconds="${2:?usage: tools/fuzz.sh TARGET SECONDS}"
[ -d "fuzz/corpus/$target" ] || { echo "tools/fuzz.sh: unknown target \"$target\" (expected scenario, family, config, checkpoint or safetensors)" >&2; exit 2; }
build=build-fuzz
if [ ! -f "$build/CMakeCache.txt" ]; then
  CC=clang CXX=clang++ cmake -S . -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DAIRLANE_FUZZ=ON \
    -DAIRLANE_PYTHON=OFF -DAIRLANE_BUILD_BENCH=OFF > /dev/null
fi
cmake --build "$build" --target "fuzz_$target" > /dev/null
work="$build/corpus-$target" artifacts="$build/artifacts-$target"
mkdir -p "$work" "$artifacts"
log="$build/fuzz-$target.log"
rc=0
ASAN_OPTIONS=detect_leaks=1 UBSAN_OPTIONS=print_stacktrace=1 \
  "$build/fuzz/fuzz_$target" "$work" "fuzz/corpus/$target" -dict="fuzz/$target.dict" \
  -max_total_time="$seconds" -timeout=1 -rss_limit_mb=4096 -print_final_stats=1 \
  -artifact_prefix="$artifacts/" > "$log" 2>&1 || rc=$?
runs=$(grep -o '^stat::number_of_executed_units: *[0-9]*' "$log" | grep -o '[0-9]*$' || echo "?")
last=$(grep -E "^#[0-9]+" "$log" | tail -1 || true)
echo "fuzz_$target: ${seconds} s, $runs inputs, exit $rc: $last"
if [ $rc -ne 0 ]; then
  grep -E "ERROR|SUMMARY|fuzz property|terminate|Test unit written" "$log" | head -20
  echo "full log: $log"
  exit 1
fi
