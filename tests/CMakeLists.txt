find_package(doctest REQUIRED)
add_library(airlane_test_main STATIC test_main.cpp)
target_link_libraries(airlane_test_main PUBLIC doctest::doctest airlane_kernels)
target_compile_definitions(airlane_test_main PUBLIC AIRLANE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

function(airlane_test name label)
  add_executable(${name} ${ARGN})
  target_link_libraries(${name} PRIVATE airlane_test_main ${AIRLANE_TEST_LIBS})
  add_test(NAME ${name} COMMAND ${name})
  set_tests_properties(${name} PROPERTIES LABELS "${label}")
endfunction()

airlane_test(test_core unit core/test_atmosphere.cpp core/test_rng.cpp core/test_scenario.cpp core/test_sector.cpp
  core/test_generate.cpp)
airlane_test(test_kernels unit kernels/test_kinematics.cpp kernels/test_separation.cpp kernels/test_neighbours.cpp
  kernels/test_reward.cpp kernels/test_episode.cpp kernels/test_uncertainty.cpp)
airlane_test(test_parity parity kernels/test_parity.cpp)
airlane_test(test_golden parity kernels/test_golden.cpp)
airlane_test(test_extremes unit kernels/test_extremes.cpp)

add_test(NAME cli COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/test_cli.sh $<TARGET_FILE:airlane> ${PROJECT_SOURCE_DIR})
set_tests_properties(cli PROPERTIES LABELS cli)

set(AIRLANE_TEST_LIBS airlane_train)
airlane_test(test_train train train/test_network.cpp train/test_dnnl.cpp train/test_rollout.cpp train/test_checkpoint.cpp)
airlane_test(test_learning learning train/test_learning.cpp)
airlane_test(test_case2_score slow train/test_case2_score.cpp)

# faults: NaN policies, full and read-only file systems, missing parents, SIGKILL while writing
add_test(NAME faults COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/test_faults.sh $<TARGET_FILE:airlane>)
set_tests_properties(faults PROPERTIES LABELS cli)

# MPI: 2 ranks on loopback equal one process bitwise; resume across rank counts; eval/capacity
# spread; a stop signal on one rank; a killed rank (in the default suite when MPI is built)
if(MPI_CXX_FOUND AND MPIEXEC_EXECUTABLE)
  add_test(NAME mpi COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/test_mpi.sh $<TARGET_FILE:airlane>)
  set_tests_properties(mpi PROPERTIES LABELS "mpi;cli" TIMEOUT 600)
endif()

add_test(NAME render COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/test_render.sh $<TARGET_FILE:airlane> ${PROJECT_SOURCE_DIR})
set_tests_properties(render PROPERTIES LABELS cli)

# crash safety: SIGKILL at random moments, resume, bitwise equal to an uninterrupted run (about a
# minute; out of the default suite: ctest -L soak)
add_test(NAME soak COMMAND bash ${PROJECT_SOURCE_DIR}/tools/soak.sh ${PROJECT_BINARY_DIR} 20)
set_tests_properties(soak PROPERTIES LABELS "soak;slow")
