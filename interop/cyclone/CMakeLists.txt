# comap-cyclone: a client of comap's fleet on Eclipse Cyclone DDS, a second
# DDS vendor, with the types Cyclone's idlc makes of comap's own IDL
# (Services/Interop tests in services_test run it against the Fast DDS
# services). ./dev installs Cyclone DDS; without it this is left out.
find_package(CycloneDDS QUIET)
if(NOT CycloneDDS_FOUND)
  message(STATUS "Cyclone DDS not found (cyclonedds-dev): comap-cyclone is not built")
  return()
endif()

set(idl_root "${PROJECT_SOURCE_DIR}/idl")
idlc_generate(TARGET comap_cyclone_idl
  FILES "${idl_root}/comap/msg/common.idl" "${idl_root}/comap/msg/fleet.idl"
        "${idl_root}/comap/msg/health.idl" "${idl_root}/comap/msg/map.idl" "${idl_root}/comap/msg/sim.idl"
  BASE_DIR "${idl_root}"
  INCLUDES "${idl_root}")
# The generated C compiled on its own, without comap's warning flags.
add_library(comap_cyclone_types STATIC)
target_link_libraries(comap_cyclone_types PRIVATE comap_cyclone_idl PUBLIC CycloneDDS::ddsc)
target_include_directories(comap_cyclone_types SYSTEM PUBLIC "${CMAKE_CURRENT_BINARY_DIR}")

find_package(CLI11 REQUIRED)
add_executable(comap-cyclone comap_cyclone.cpp)
target_link_libraries(comap-cyclone PRIVATE comap_cyclone_types CLI11::CLI11 comap::version)
set_target_properties(comap-cyclone PROPERTIES RUNTIME_OUTPUT_DIRECTORY "${CMAKE_BINARY_DIR}/bin")
comap_warnings(comap-cyclone)
