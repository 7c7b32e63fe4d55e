# the rates behind `airlane bench` (always built: the command needs them)
add_library(airlane_bench STATIC rates.cpp)
target_link_libraries(airlane_bench PUBLIC airlane_train)

# per-kernel Google Benchmark binaries
if(AIRLANE_BUILD_BENCH)
  find_package(benchmark REQUIRED)
  add_executable(bench_step bench_step.cpp)
  target_link_libraries(bench_step PRIVATE airlane_kernels benchmark::benchmark)
  add_test(NAME bench_step_smoke COMMAND bench_step --benchmark_min_time=0.01)
  set_tests_properties(bench_step_smoke PROPERTIES LABELS bench-smoke)
endif()
