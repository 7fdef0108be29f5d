# Every comap program answers --version with one line: its name, the project
# version and the commit it was built from (or "unknown" outside a git checkout).
#   cmake -DBIN=<build/bin> -DVERSION=<x.y.z> -P version_test.cmake
cmake_minimum_required(VERSION 3.22)  # policies of this project in script mode (IN_LIST, ...)
foreach(program comap comap-sim comap-mapping comap-planner comap-robot comap-scene comap-trainer comap-rollout)
  execute_process(COMMAND "${BIN}/${program}" --version RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
  string(REPLACE "." "\\." version_re "${VERSION}")
  if(NOT rc EQUAL 0 OR NOT out MATCHES "^${program} ${version_re} \\(commit ([0-9a-f]+|unknown)\\)\n$")
    message(FATAL_ERROR "${program} --version answered (${rc}):\n${out}${err}")
  endif()
  set(commit "${CMAKE_MATCH_1}")
  string(LENGTH "${commit}" n)
  if(NOT commit STREQUAL "unknown" AND NOT n EQUAL 40)
    message(FATAL_ERROR "${program} --version: '${commit}' is not a full commit hash")
  endif()
  list(APPEND commits "${commit}")
endforeach()
# Not compared across programs: after a partial build (./dev demo builds four
# of the six) the others rightly name the commit they were built from.
list(REMOVE_DUPLICATES commits)
string(JOIN ", " commits ${commits})
message(STATUS "every program answers version ${VERSION}; commits: ${commits}")
