#!/usr/bin/env bash
# ThreadSanitizer over the multi-threaded code: the step kernels (scalar == SIMD across 1 and 2
# threads), the kernel tests, and the learner/trainer tests (rollouts, updates, checkpoints).
#   tools/tsan.sh [BUILD_DIR]      (default build-tsan)
# clang + LLVM's OpenMP runtime (libomp-dev): libomp carries the annotations that make its barriers
# and locks visible to TSan (GCC's libgomp does not, and gives false reports). The runtime itself is
# not instrumented, hence ignore_noninstrumented_modules. oneDNN (Debian's, built for libgomp) runs
# its GOMP_* calls on libomp's compatibility entry points in this build.
set -euo pipefail
cd "$(dirname "$0")/.."
build="${1:-build-tsan}"
werror=OFF
[ "${CI:-}" = true ] && werror=ON
CC=clang CXX=clang++ cmake -S . -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DAIRLANE_TSAN=ON \
  -DAIRLANE_PYTHON=OFF -DAIRLANE_BUILD_BENCH=OFF -DAIRLANE_WERROR=$werror > /dev/null
cmake --build "$build" -j "${JOBS:-$(nproc)}" --target test_parity test_kernels test_train
export TSAN_OPTIONS="halt_on_error=1 ignore_noninstrumented_modules=1 ${TSAN_OPTIONS:-}" OMP_NUM_THREADS=2
# test_parity: only its cases that step on several threads (the rest compare one-thread steps,
# where there is nothing for TSan to find)
echo "== TSan: test_kernels"
"$build/tests/test_kernels"
echo "== TSan: test_parity (the thread-count cases)"
"$build/tests/test_parity" --test-case="*thread count*"
echo "== TSan: test_train"
"$build/tests/test_train"
echo "== TSan: no data race reported"
