# libFuzzer harnesses (AIRLANE_FUZZ=ON, clang): each links the loaders it fuzzes, built with ASan +
# UBSan (airlane_flags). tools/fuzz.sh TARGET SECONDS fuzzes one; the CTest label `fuzz` replays the
# committed corpus (seeds and fixed crash reproducers) through each harness.
set(AIRLANE_FUZZ_TARGETS scenario family config checkpoint safetensors)
add_custom_target(fuzz_all)
foreach(t ${AIRLANE_FUZZ_TARGETS})
  add_executable(fuzz_${t} fuzz_${t}.cpp)
  target_link_libraries(fuzz_${t} PRIVATE airlane_train)
  target_link_options(fuzz_${t} PRIVATE -fsanitize=fuzzer)
  add_dependencies(fuzz_all fuzz_${t})
  # -runs=0: run every corpus file once, no mutation
  add_test(NAME fuzz_replay_${t}
           COMMAND fuzz_${t} -runs=0 -timeout=5 ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${t})
  set_tests_properties(fuzz_replay_${t} PROPERTIES LABELS fuzz
                       ENVIRONMENT "ASAN_OPTIONS=detect_leaks=1;UBSAN_OPTIONS=print_stacktrace=1")
endforeach()
