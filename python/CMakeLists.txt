# the Python module: build/python/airlane/ is an importable package (the compiled _airlane + __init__.py)
pybind11_add_module(_airlane module.cpp)
target_link_libraries(_airlane PRIVATE airlane_train)
set(AIRLANE_PY_DIR ${PROJECT_BINARY_DIR}/python/airlane)
set_target_properties(_airlane PROPERTIES LIBRARY_OUTPUT_DIRECTORY ${AIRLANE_PY_DIR})
configure_file(airlane/__init__.py ${AIRLANE_PY_DIR}/__init__.py COPYONLY)
configure_file(airlane/torch_policy.py ${AIRLANE_PY_DIR}/torch_policy.py COPYONLY)

if(BUILD_TESTING)
  add_test(NAME python COMMAND ${Python3_EXECUTABLE} -m pytest -q -p no:cacheprovider ${CMAKE_CURRENT_SOURCE_DIR}/tests)
  set_tests_properties(python PROPERTIES LABELS python PROCESSORS 2 TIMEOUT 600
    ENVIRONMENT "PYTHONPATH=${PROJECT_BINARY_DIR}/python;AIRLANE_BIN=$<TARGET_FILE:airlane>;AIRLANE_SOURCE_DIR=${PROJECT_SOURCE_DIR}")
endif()

# the documented install step, from a clean directory: a venv whose python imports airlane
if(BUILD_TESTING)
  add_test(NAME python-env COMMAND bash -c
    "set -e; d=$(mktemp -d); trap 'rm -rf $d' EXIT; bash ${PROJECT_SOURCE_DIR}/tools/python-env.sh $d/venv $(realpath --relative-to=${PROJECT_SOURCE_DIR} ${PROJECT_BINARY_DIR}) >/dev/null; cd $d; $d/venv/bin/python -c 'import airlane, numpy; e = airlane.VecEnv(\"case2\", num_envs=2); o, i = e.reset(); assert o.shape[0] == 2; print(\"ok\")'")
  set_tests_properties(python-env PROPERTIES LABELS python PROCESSORS 2 TIMEOUT 300 PASS_REGULAR_EXPRESSION "^ok")
endif()

# the PyTorch PPO example's smoke run (3 small iterations; the loss finite and moving), where
# Debian's python3-torch is installed
if(BUILD_TESTING)
  execute_process(COMMAND ${Python3_EXECUTABLE} -c "import torch" RESULT_VARIABLE _no_torch OUTPUT_QUIET ERROR_QUIET)
  if(_no_torch EQUAL 0)
    add_test(NAME ppo_torch_smoke COMMAND ${Python3_EXECUTABLE} ${PROJECT_SOURCE_DIR}/examples/ppo_torch.py --smoke --threads 2)
    set_tests_properties(ppo_torch_smoke PROPERTIES LABELS "python;torch" PROCESSORS 2 TIMEOUT 600
      ENVIRONMENT "PYTHONPATH=${PROJECT_BINARY_DIR}/python")
  else()
    message(STATUS "python3-torch not installed: the PPO example's smoke test is not registered")
  endif()
endif()
