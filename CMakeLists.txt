cmake_minimum_required(VERSION 3.22)
project(comap VERSION 0.1.0 LANGUAGES C CXX)

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)

list(APPEND CMAKE_MODULE_PATH "${CMAKE_CURRENT_SOURCE_DIR}/cmake")
include(ComapHelpers)
include(ComapTorch)

# OFF builds the programs alone (the container image's build stage): no
# GoogleTest or Google Benchmark needed.
option(COMAP_BUILD_TESTS "build the tests and the benchmarks" ON)
if(COMAP_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  include(GoogleTest)
endif()

# The source tree's ../shared (floor plans, paper) is optional: tests that read it
# skip with a message where it is absent. Nothing at run time depends on it.
get_filename_component(COMAP_SHARED_DIR "${CMAKE_CURRENT_SOURCE_DIR}/../shared" ABSOLUTE)
set(COMAP_LOOPBACK_PROFILE "${CMAKE_CURRENT_SOURCE_DIR}/deploy/profiles/loopback.xml")

add_subdirectory(core)
add_subdirectory(fleet_sim)
add_subdirectory(idl)
add_subdirectory(services)
add_subdirectory(training)
add_subdirectory(interop/cyclone)
if(COMAP_BUILD_TESTS)
  add_subdirectory(tests)
  add_subdirectory(bench)
endif()

# cmake --install build --prefix DIR: the programs in DIR/bin (comap_add_program)
# and what they read at run time under DIR/share/comap, where they look first
# (core/paths.hpp): the DDS profiles, the shipped model and the default config.
install(FILES deploy/profiles/loopback.xml deploy/profiles/shm.xml deploy/profiles/lan.xml DESTINATION share/comap/profiles)
install(FILES models/neuralcomapping.pt models/README.md models/ans-cen.pt models/ans-cen.md models/ans-decen.pt models/ans-decen.md DESTINATION share/comap/models)
install(FILES config/default.yaml DESTINATION share/comap/config)
# The DDS Security kit: makes a fleet's CA, identities and secure profiles
# from the installed profiles beside it (docs/deploy.md, "DDS Security").
install(PROGRAMS deploy/security/make-fleet-security DESTINATION share/comap/security)
