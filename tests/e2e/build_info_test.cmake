# The header behind --version, written by cmake/ComapBuildInfo.cmake: the
# checkout's HEAD for the source tree, "unknown" for sources that are not the
# top of a git checkout (a tarball; here a folder inside the build tree, which
# git would otherwise place in this repository).
#   cmake -DSCRIPT=<ComapBuildInfo.cmake> -DSOURCE_DIR=<source tree> -DWORK=<scratch dir> -P build_info_test.cmake
cmake_minimum_required(VERSION 3.22)  # policies of this project in script mode (IN_LIST, ...)
file(REMOVE_RECURSE "${WORK}")
file(MAKE_DIRECTORY "${WORK}/tarball")

function(build_info source out)
  execute_process(COMMAND "${CMAKE_COMMAND}" -DSOURCE_DIR=${source} -DVERSION=9.8.7 -DOUT=${out} -P "${SCRIPT}"
                  RESULT_VARIABLE rc ERROR_VARIABLE err)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "ComapBuildInfo.cmake failed for ${source}:\n${err}")
  endif()
endfunction()

build_info("${WORK}/tarball" "${WORK}/tarball.hpp")
file(READ "${WORK}/tarball.hpp" text)
if(NOT text MATCHES "#define COMAP_VERSION \"9\\.8\\.7\"" OR NOT text MATCHES "#define COMAP_GIT_COMMIT \"unknown\"")
  message(FATAL_ERROR "outside a checkout, expected version 9.8.7 and commit unknown:\n${text}")
endif()

# A second run with the same answer leaves the header alone, so nothing recompiles.
file(TIMESTAMP "${WORK}/tarball.hpp" stamp "%s")
execute_process(COMMAND "${CMAKE_COMMAND}" -E sleep 1.1)  # past the timestamp's one-second grain
build_info("${WORK}/tarball" "${WORK}/tarball.hpp")
file(TIMESTAMP "${WORK}/tarball.hpp" stamp_after "%s")
if(NOT stamp STREQUAL stamp_after)
  message(FATAL_ERROR "an unchanged build info rewrote the header")
endif()

find_package(Git QUIET)
execute_process(COMMAND "${GIT_EXECUTABLE}" rev-parse HEAD WORKING_DIRECTORY "${SOURCE_DIR}" RESULT_VARIABLE rc
                OUTPUT_VARIABLE head ERROR_QUIET OUTPUT_STRIP_TRAILING_WHITESPACE)
if(GIT_FOUND AND rc EQUAL 0 AND EXISTS "${SOURCE_DIR}/.git")
  set(expected "${head}")
else()
  set(expected unknown)  # the sources themselves came from a tarball
endif()
build_info("${SOURCE_DIR}" "${WORK}/source.hpp")
file(READ "${WORK}/source.hpp" text)
if(NOT text MATCHES "#define COMAP_GIT_COMMIT \"${expected}\"")
  message(FATAL_ERROR "for the source tree, expected commit ${expected}:\n${text}")
endif()
message(STATUS "build info: ${expected} for the sources, unknown outside a checkout")
