find_package(doctest REQUIRED)
add_library(airlane_test_main STATIC test_main.cpp)
target_link_libraries(airlane_test_main PUBLIC doctest::doctest airlane_kernels)
target_compile_definitions(airlane_test_main PUBLIC AIRLANE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

# Under `ctest -j N` no test may oversubscribe the cores (issue 31): a test that runs OpenMP or
# several processes declares the cores it uses (PROCESSORS), so ctest never runs two such tests
# beside each other on a 2-core machine. Timeouts are at least 5x the quiet duration (README, Tests).
set(AIRLANE_TEST_CORES 2)
# the sanitizers run the same tests 3-10x slower (ASan test_parity: 189 s at -O1, with fewer seeds)
set(AIRLANE_TEST_TIMEOUT 900)
if(AIRLANE_SANITIZE OR AIRLANE_FUZZ OR AIRLANE_TSAN)
  set(AIRLANE_TEST_TIMEOUT 3600)
endif()
function(airlane_test name label cores)
  add_executable(${name} ${ARGN})
  target_link_libraries(${name} PRIVATE airlane_test_main ${AIRLANE_TEST_LIBS})
  # one unity batch per test binary: its sources share their (heavy) headers
  set_target_properties(${name} PROPERTIES UNITY_BUILD ${AIRLANE_UNITY} UNITY_BUILD_BATCH_SIZE 16)
  add_test(NAME ${name} COMMAND ${name})
  # OpenMP's default team (the controllers' and shields' loops over instances) is that many threads too
  set_tests_properties(${name} PROPERTIES LABELS "${label}" PROCESSORS ${cores} TIMEOUT ${AIRLANE_TEST_TIMEOUT}
                       ENVIRONMENT OMP_NUM_THREADS=${cores})
endfunction()

airlane_test(test_core unit 1 core/test_atmosphere.cpp core/test_rng.cpp core/test_scenario.cpp core/test_sector.cpp
  core/test_generate.cpp core/test_stats.cpp core/test_fleet.cpp)
airlane_test(test_kernels unit 1 kernels/test_kinematics.cpp kernels/test_separation.cpp kernels/test_neighbours.cpp
  kernels/test_reward.cpp kernels/test_episode.cpp kernels/test_uncertainty.cpp kernels/test_safety.cpp kernels/test_fleet.cpp
  kernels/test_ceiling.cpp)
airlane_test(test_parity parity ${AIRLANE_TEST_CORES} kernels/test_parity.cpp)
airlane_test(test_golden parity ${AIRLANE_TEST_CORES} kernels/test_golden.cpp)
airlane_test(test_extremes unit 1 kernels/test_extremes.cpp)
airlane_test(test_threads unit ${AIRLANE_TEST_CORES} core/test_threads.cpp)
add_test(NAME test_threads_bound COMMAND test_threads)
set_tests_properties(test_threads_bound PROPERTIES LABELS unit PROCESSORS ${AIRLANE_TEST_CORES} TIMEOUT 300
                     ENVIRONMENT "OMP_NUM_THREADS=${AIRLANE_TEST_CORES};OMP_PROC_BIND=true;OMP_PLACES=threads")

add_test(NAME cli COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/test_cli.sh $<TARGET_FILE:airlane> ${PROJECT_SOURCE_DIR})
set_tests_properties(cli PROPERTIES LABELS cli PROCESSORS ${AIRLANE_TEST_CORES} TIMEOUT 1200)

set(AIRLANE_TEST_LIBS airlane_train)
airlane_test(test_train train ${AIRLANE_TEST_CORES} train/test_network.cpp train/test_dnnl.cpp train/test_rollout.cpp train/test_checkpoint.cpp
  train/test_tables.cpp)
airlane_test(test_learning learning ${AIRLANE_TEST_CORES} train/test_learning.cpp)
airlane_test(test_case2_score slow ${AIRLANE_TEST_CORES} train/test_case2_score.cpp)

# faults: NaN policies, full and read-only file systems, missing parents, SIGKILL while writing
add_test(NAME faults COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/test_faults.sh $<TARGET_FILE:airlane>)
set_tests_properties(faults PROPERTIES LABELS cli PROCESSORS ${AIRLANE_TEST_CORES} TIMEOUT 600)

# MPI: 2 ranks on loopback equal one process bitwise; resume across rank counts; eval/capacity
# spread; a stop signal on one rank; a killed rank (in the default suite when MPI is built)
if(MPI_CXX_FOUND AND MPIEXEC_EXECUTABLE)
  add_test(NAME mpi COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/test_mpi.sh $<TARGET_FILE:airlane>)
  set_tests_properties(mpi PROPERTIES LABELS "mpi;cli" PROCESSORS ${AIRLANE_TEST_CORES} TIMEOUT 600)
endif()

add_test(NAME render COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/test_render.sh $<TARGET_FILE:airlane> ${PROJECT_SOURCE_DIR})
set_tests_properties(render PROPERTIES LABELS cli PROCESSORS ${AIRLANE_TEST_CORES} TIMEOUT 600)

# crash safety: SIGKILL at random moments, resume, bitwise equal to an uninterrupted run (about a
# minute; out of the default suite: ctest -L soak)
add_test(NAME soak COMMAND bash ${PROJECT_SOURCE_DIR}/tools/soak.sh ${PROJECT_BINARY_DIR} 20)
set_tests_properties(soak PROPERTIES LABELS "soak;slow" PROCESSORS ${AIRLANE_TEST_CORES} TIMEOUT 1800)
