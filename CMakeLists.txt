cmake_minimum_required(VERSION 3.25)
project(airlane VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
# the static libraries also link into the Python module
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE RelWithDebInfo CACHE STRING "" FORCE)
endif()

option(AIRLANE_NATIVE "compile for the build machine's ISA (-march=native)" ON)
option(AIRLANE_SIMD "use xsimd kernels (OFF: the simd variants run on plain floats)" ON)
option(AIRLANE_WERROR "treat warnings as errors" OFF)
option(AIRLANE_SANITIZE "build with ASan + UBSan" OFF)
option(AIRLANE_BUILD_BENCH "build the Google Benchmark binaries" ON)
# unity batches where compile time is headers (the command, the core and trainer glue, the tests):
# a third less build time; OFF recompiles one file per edit instead of its batch
option(AIRLANE_UNITY "compile the header-heavy targets as unity batches" ON)
option(AIRLANE_FUZZ "build the libFuzzer harnesses (clang), everything with ASan + UBSan" OFF)
option(AIRLANE_TSAN "build with ThreadSanitizer (clang + LLVM's libomp)" OFF)

find_package(OpenMP REQUIRED)
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
# xsimd is header-only; Debian's CMake config drags in xtl, which we do not need
find_path(XSIMD_INCLUDE_DIR xsimd/xsimd.hpp REQUIRED)
find_package(nlohmann_json REQUIRED)
find_package(CLI11 REQUIRED)
find_package(fmt REQUIRED)
# oneDNN (Debian libdnnl-dev 2.6, built with the OpenMP runtime: it shares libgomp with our threads)
find_package(dnnl REQUIRED)

# the flags every target shares: same rounding on every path
add_library(airlane_flags INTERFACE)
target_compile_options(airlane_flags INTERFACE -Wall -Wextra -Wshadow -ffp-contract=off -fno-fast-math)
# GCC 12 warns inside its own avx512fintrin.h (_mm512_undefined_* in xsimd gathers/casts): a false positive
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
  target_compile_options(airlane_flags INTERFACE -Wno-maybe-uninitialized)
endif()
# the kernels want -O3; asserts stay in RelWithDebInfo; the kernels want -O3
target_compile_options(airlane_flags INTERFACE $<$<CONFIG:RelWithDebInfo,Release>:-O3>)
if(AIRLANE_NATIVE)
  target_compile_options(airlane_flags INTERFACE -march=native)
endif()
if(NOT AIRLANE_SIMD)
  target_compile_definitions(airlane_flags INTERFACE AIRLANE_NO_SIMD=1)
endif()
if(AIRLANE_WERROR)
  target_compile_options(airlane_flags INTERFACE -Werror)
endif()
# ASan + UBSan: the sanitizer build, and under the fuzz harnesses too
if(AIRLANE_SANITIZE OR AIRLANE_FUZZ)
  target_compile_options(airlane_flags INTERFACE -fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  target_link_options(airlane_flags INTERFACE -fsanitize=address,undefined)
  # invariant checks (core/assert.hpp) stay on in the sanitizer build
  target_compile_definitions(airlane_flags INTERFACE AIRLANE_CHECKS=1)
endif()
if(AIRLANE_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "AIRLANE_FUZZ needs clang (libFuzzer): cmake -DCMAKE_CXX_COMPILER=clang++ ...")
  endif()
  # coverage instrumentation everywhere; fuzz/CMakeLists.txt links the harnesses with libFuzzer
  target_compile_options(airlane_flags INTERFACE -fsanitize=fuzzer-no-link)
endif()
if(AIRLANE_TSAN)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "AIRLANE_TSAN needs clang and libomp (GCC's libgomp is invisible to TSan)")
  endif()
  target_compile_options(airlane_flags INTERFACE -fsanitize=thread -fno-omit-frame-pointer)
  target_link_options(airlane_flags INTERFACE -fsanitize=thread)
endif()
# the sanitizer builds check behaviour, not speed: -O1 with line tables (what the sanitizers' own
# docs advise) compiles in about half the time of -O3 -g and still gives symbolized reports
if(AIRLANE_SANITIZE OR AIRLANE_FUZZ OR AIRLANE_TSAN)
  target_compile_options(airlane_flags INTERFACE -O1 $<IF:$<CXX_COMPILER_ID:Clang>,-gline-tables-only,-g1>)
endif()
target_include_directories(airlane_flags INTERFACE ${PROJECT_SOURCE_DIR})

# built-in scenarios ship as files and are embedded into the library
set(AIRLANE_BUILTIN_SCENARIOS case1 case2 case1-dense case3 case1-rotated case1-mixed case1-dense-mixed case2-mixed case3-mixed uam uam-dense uam-dense-xl)
set(_embed "")
foreach(name ${AIRLANE_BUILTIN_SCENARIOS})
  file(READ ${PROJECT_SOURCE_DIR}/scenarios/${name}.json _text)
  string(APPEND _embed "  {\"${name}\", R\"airlane_json(${_text})airlane_json\"},\n")
  set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/scenarios/${name}.json)
endforeach()
# the aircraft type table ships as a file and is embedded too
file(READ ${PROJECT_SOURCE_DIR}/data/aircraft_types.json AIRLANE_FLEET_JSON)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/data/aircraft_types.json)
configure_file(core/builtin_scenarios.cpp.in ${PROJECT_BINARY_DIR}/builtin_scenarios.cpp @ONLY)
# the training presets ship as experiment files and are embedded into the trainer
foreach(name default mlp paper)
  string(TOUPPER ${name} _up)
  file(READ ${PROJECT_SOURCE_DIR}/experiments/${name}.json AIRLANE_PRESET_${_up})
  set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/experiments/${name}.json)
endforeach()
configure_file(train/presets.cpp.in ${PROJECT_BINARY_DIR}/presets.cpp @ONLY)
# the replay viewer's page, embedded into the command
file(READ ${PROJECT_SOURCE_DIR}/output/assets/render.html AIRLANE_RENDER_HTML)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/output/assets/render.html)
configure_file(output/render_template.cpp.in ${PROJECT_BINARY_DIR}/render_template.cpp @ONLY)

add_library(airlane_core STATIC
  core/scenario.cpp core/sector.cpp core/batch.cpp core/metrics.cpp core/io.cpp core/generate.cpp core/threads.cpp core/stats.cpp core/signals.cpp core/fleet.cpp
  ${PROJECT_BINARY_DIR}/builtin_scenarios.cpp)
target_link_libraries(airlane_core PUBLIC airlane_flags nlohmann_json::nlohmann_json fmt::fmt Eigen3::Eigen OpenMP::OpenMP_CXX)
set_target_properties(airlane_core PROPERTIES UNITY_BUILD ${AIRLANE_UNITY} UNITY_BUILD_BATCH_SIZE 6)

# output formats that the trainer, the command and the Python module write (output/: SVG plots,
# tables, the HTML replay)
add_library(airlane_output STATIC output/svg.cpp output/tables.cpp output/replay.cpp ${PROJECT_BINARY_DIR}/render_template.cpp)
target_link_libraries(airlane_output PUBLIC airlane_flags airlane_kernels nlohmann_json::nlohmann_json fmt::fmt)

add_library(airlane_kernels STATIC kernels/events.cpp kernels/kinematics.cpp kernels/spawn_exit.cpp
  kernels/separation.cpp kernels/observe.cpp kernels/reward.cpp kernels/step.cpp kernels/control.cpp kernels/runner.cpp
  kernels/ceiling.cpp)
target_include_directories(airlane_kernels SYSTEM PUBLIC ${XSIMD_INCLUDE_DIR})
target_link_libraries(airlane_kernels PUBLIC airlane_core OpenMP::OpenMP_CXX)

add_library(airlane_train STATIC
  train/mlp.cpp train/adam.cpp train/ppo.cpp train/policy.cpp train/rollout.cpp train/learner.cpp
  train/checkpoint.cpp train/export.cpp train/config.cpp train/runlog.cpp train/dnnl_net.cpp train/trainer.cpp train/run_state.cpp train/selection.cpp train/sectors.cpp train/evaluate.cpp train/comm.cpp
  ${PROJECT_BINARY_DIR}/presets.cpp)
target_link_libraries(airlane_train PUBLIC airlane_kernels airlane_output Eigen3::Eigen DNNL::dnnl)
# unity batches for the glue (their compile time is the JSON and Eigen headers); the two heavy
# network sources compile on their own, beside the batches
set_target_properties(airlane_train PROPERTIES UNITY_BUILD ${AIRLANE_UNITY} UNITY_BUILD_BATCH_SIZE 8)
set_source_files_properties(train/mlp.cpp train/dnnl_net.cpp PROPERTIES SKIP_UNITY_BUILD_INCLUSION ON)
# the version a run directory records (RUN/version.txt): git describe at build time (every build
# runs cmake/version.cmake; version.cpp changes, and is recompiled, only when the description does)
add_custom_target(airlane_version ALL
  COMMAND ${CMAKE_COMMAND} -DSRC=${PROJECT_SOURCE_DIR} -DOUT=${PROJECT_BINARY_DIR}/version.cpp
          -DFALLBACK=${PROJECT_VERSION} -P ${PROJECT_SOURCE_DIR}/cmake/version.cmake
  BYPRODUCTS ${PROJECT_BINARY_DIR}/version.cpp
  COMMENT "git describe")
target_sources(airlane_train PRIVATE ${PROJECT_BINARY_DIR}/version.cpp)
add_dependencies(airlane_train airlane_version)
# many machines: Open MPI from Debian (libopenmpi-dev); without it one process, and mpirun refused
option(AIRLANE_MPI "data-parallel training over MPI when MPI is found" ON)
if(AIRLANE_MPI)
  set(MPI_CXX_SKIP_MPICXX ON)  # the C API only (no deprecated C++ bindings)
  find_package(MPI COMPONENTS CXX)
  if(MPI_CXX_FOUND)
    target_link_libraries(airlane_train PRIVATE MPI::MPI_CXX)
    target_compile_definitions(airlane_train PRIVATE AIRLANE_HAVE_MPI)
  else()
    message(WARNING "MPI not found (libopenmpi-dev): airlane runs as one process")
  endif()
endif()
# our own threads split the batch; Eigen must not start its own inside them
target_compile_definitions(airlane_train PUBLIC EIGEN_DONT_PARALLELIZE)

add_executable(airlane tools/main.cpp tools/cmd_sim.cpp tools/cmd_bench.cpp tools/cmd_scenario.cpp
  tools/report.cpp tools/controllers.cpp tools/cmd_train.cpp tools/cmd_eval.cpp tools/cmd_export.cpp
  tools/cmd_render.cpp tools/cmd_plot.cpp tools/cmd_capacity.cpp tools/cmd_robustness.cpp tools/cmd_safety.cpp
  tools/cmd_ceiling.cpp)
target_link_libraries(airlane PRIVATE airlane_train airlane_bench CLI11::CLI11)
# the command's sources are glue over the libraries, and their compile time is all headers (CLI11,
# nlohmann-json, fmt, Eigen): two unity batches parse them twice instead of fifteen times
set_target_properties(airlane PROPERTIES UNITY_BUILD ${AIRLANE_UNITY} UNITY_BUILD_BATCH_SIZE 8)

include(CTest)
if(BUILD_TESTING)
  add_subdirectory(tests)
endif()

# the Python module (pybind11 + numpy from Debian, for the system interpreter they serve)
option(AIRLANE_PYTHON "build the Python module" ON)
if(AIRLANE_PYTHON)
  if(NOT DEFINED Python3_EXECUTABLE AND EXISTS /usr/bin/python3)
    set(Python3_EXECUTABLE /usr/bin/python3)
  endif()
  find_package(Python3 COMPONENTS Interpreter Development.Module NumPy)
  find_package(pybind11 CONFIG)
  if(Python3_FOUND AND Python3_NumPy_FOUND AND pybind11_FOUND)
    add_subdirectory(python)
  else()
    message(WARNING "Python module not built: needs python3-dev, python3-numpy, pybind11-dev")
  endif()
endif()
add_subdirectory(bench)
if(AIRLANE_FUZZ)
  add_subdirectory(fuzz)
endif()
