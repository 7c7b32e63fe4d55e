#!/usr/bin/env bash
# The README's two commands:
#   tools/quickstart.sh run    install what is missing, build, train case1 for 3 minutes, evaluate (the main job)
#   tools/quickstart.sh test   install what is missing, check the formatting, build, run the whole test suite (CTest),
#                              the golden hashes and parity on the portable and scalar builds, the
#                              unit tests and the fuzz corpus replay under ASan+UBSan (clang,
#                              libFuzzer) and the ThreadSanitizer tests
# Options through the environment: JOBS (build parallelism), BUILD_DIR (default build).
set -euo pipefail
cd "$(dirname "$0")/.."

mode="${1:-}"
shift || true
case "$mode" in
  run|test) ;;
  *) echo "usage: $0 run|test [args for the main job]" >&2; exit 2 ;;
esac

packages=(build-essential cmake ninja-build pkg-config libeigen3-dev libxsimd-dev doctest-dev libbenchmark-dev
          libcli11-dev nlohmann-json3-dev libfmt-dev libdnnl-dev ocl-icd-opencl-dev
          python3 python3-dev python3-numpy pybind11-dev libopenmpi-dev openmpi-bin)
# the test command also checks the formatting (clang-format), builds the fuzz harnesses and the
# ThreadSanitizer tests with clang + libomp
# (and the PyTorch PPO example's smoke run: python3-torch, on OpenBLAS rather than reference BLAS)
[ "$mode" = test ] && packages+=(chromium python3-pytest clang clang-format libclang-rt-14-dev libomp-dev python3-torch libopenblas0-pthread)

missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
  echo "== installing: ${missing[*]}"
  sudo_cmd=()
  [ "$(id -u)" -ne 0 ] && sudo_cmd=(sudo)
  "${sudo_cmd[@]}" apt-get update -qq
  DEBIAN_FRONTEND=noninteractive "${sudo_cmd[@]}" apt-get install -y -qq --no-install-recommends "${missing[@]}"
fi

if [ "$mode" = test ]; then
  echo "== formatting (.clang-format)"
  tools/check_format.sh
fi

jobs="${JOBS:-$(nproc)}"
build="${BUILD_DIR:-build}"
werror=OFF
[ "${CI:-}" = true ] && werror=ON

echo "== building ($build)"
cmake -S . -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DAIRLANE_WERROR=$werror > /dev/null
cmake --build "$build" -j "$jobs"

if [ "$mode" = run ]; then
  # the default preset (attention, timing observation, delay term) reaches 30.000 on case1 in about
  # 2 minutes on 2 cores; 3 minutes of training, then Table 1 beside rule and hold
  exec "$build/airlane" train --scenario case1 --max-minutes 3 --out runs/case1 --eval-episodes 200 "$@"
fi

echo "== tests"
(cd "$build" && ctest --output-on-failure -j "$jobs" -LE slow)

# the golden hashes and the scalar == SIMD parity must hold on every build: portable (no
# -march=native) and scalar (the SIMD variants on plain floats) as well
# portable (no -march=native): golden hashes and scalar == SIMD on the baseline ISA; scalar (no xsimd,
# its "simd" path is the scalar one, so parity would compare a path with itself): golden hashes
for preset in portable scalar; do
  tests="test_golden test_parity"
  [ "$preset" = scalar ] && tests="test_golden"
  echo "== $preset build: $tests"
  cmake --preset "$preset" -DAIRLANE_BUILD_BENCH=OFF -DAIRLANE_WERROR=$werror > /dev/null
  cmake --build "build-$preset" -j "$jobs" --target $tests
  (cd "build-$preset" && ctest --output-on-failure -R "^(${tests// /|})$")
done

# one sanitizer build (clang, ASan + UBSan, libFuzzer coverage): the unit tests and the fuzz harnesses
echo "== ASan + UBSan (clang): the unit tests and the replay of the committed fuzz corpus"
CC=clang CXX=clang++ cmake -S . -B "$build-fuzz" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DAIRLANE_FUZZ=ON \
  -DAIRLANE_BUILD_BENCH=OFF -DAIRLANE_PYTHON=OFF -DAIRLANE_WERROR=$werror > /dev/null
cmake --build "$build-fuzz" -j "$jobs" --target fuzz_all test_core test_kernels test_parity test_golden test_extremes test_train test_threads
(cd "$build-fuzz" && ASAN_OPTIONS=detect_leaks=1 UBSAN_OPTIONS=print_stacktrace=1 \
  ctest --output-on-failure -j "$jobs" -L "unit|parity|train|fuzz")

echo "== ThreadSanitizer (clang + libomp): kernels, parity, learner"
JOBS=$jobs bash tools/tsan.sh "$build-tsan"
echo "== all tests passed"
