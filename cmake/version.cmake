# Writes OUT (a C++ source) with `git describe --always --dirty --tags` of SRC, or FALLBACK outside a
# clone; run at every build, it rewrites OUT only when the text changes, so an unchanged tree
# rebuilds nothing.
execute_process(COMMAND git describe --always --dirty --tags WORKING_DIRECTORY "${SRC}" OUTPUT_VARIABLE v
                OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET RESULT_VARIABLE rc)
if(NOT rc EQUAL 0 OR v STREQUAL "")
  set(v "${FALLBACK}")
endif()
set(text "// generated at build time by cmake/version.cmake\nnamespace airlane::train {\nconst char* build_version() { return \"${v}\"; }\n}  // namespace airlane::train\n")
set(old "")
if(EXISTS "${OUT}")
  file(READ "${OUT}" old)
endif()
if(NOT old STREQUAL text)
  file(WRITE "${OUT}" "${text}")
endif()
