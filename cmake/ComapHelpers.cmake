# Helpers shared by every folder: one way to declare a library, a test and the IDL types.

# Warnings on for comap's own code only (never for generated or third-party code).
function(comap_warnings target)
  target_compile_options(${target} PRIVATE -Wall -Wextra -Wpedantic)
endfunction()

# comap_add_library(<name> SOURCES ... [PUBLIC_DEPS ...] [PRIVATE_DEPS ...])
# Builds target comap_<name> with alias comap::<name>; public headers live in
# <folder>/include.
function(comap_add_library name)
  cmake_parse_arguments(ARG "" "" "SOURCES;PUBLIC_DEPS;PRIVATE_DEPS" ${ARGN})
  add_library(comap_${name} ${ARG_SOURCES})
  add_library(comap::${name} ALIAS comap_${name})
  target_include_directories(comap_${name} PUBLIC
    $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
  target_link_libraries(comap_${name} PUBLIC ${ARG_PUBLIC_DEPS} PRIVATE ${ARG_PRIVATE_DEPS})
  comap_warnings(comap_${name})
endfunction()

# comap_add_test(<name> SOURCES ... [DEPS ...] [LABELS ...])
# A GoogleTest executable registered with ctest, one ctest entry per test case.
function(comap_add_test name)
  cmake_parse_arguments(ARG "" "" "SOURCES;DEPS;LABELS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE ${ARG_DEPS} GTest::gtest GTest::gmock GTest::gtest_main)
  target_compile_definitions(${name} PRIVATE
    COMAP_SHARED_DIR="${COMAP_SHARED_DIR}"
    COMAP_LOOPBACK_PROFILE="${COMAP_LOOPBACK_PROFILE}")
  comap_warnings(${name})
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES LABELS "${ARG_LABELS}")
endfunction()

# comap_generate_idl(<target> ROOT <dir> PACKAGE <comap/msg> FILES a.idl b.idl ...)
# Runs fastddsgen at build time into the build tree (never into the sources) and
# builds the generated types and their PubSubTypes into a library. All files of
# one package go through one fastddsgen call: it regenerates included files too,
# so separate calls would write the same outputs twice.
function(comap_generate_idl target)
  cmake_parse_arguments(ARG "" "ROOT;PACKAGE" "FILES" ${ARGN})
  find_program(FASTDDSGEN fastddsgen REQUIRED)
  set(out_root "${CMAKE_CURRENT_BINARY_DIR}/generated")
  set(out_dir "${out_root}/${ARG_PACKAGE}")
  set(inputs "")
  set(generated "")
  foreach(idl ${ARG_FILES})
    get_filename_component(stem "${idl}" NAME_WE)
    list(APPEND inputs "${ARG_ROOT}/${ARG_PACKAGE}/${idl}")
    list(APPEND generated
      "${out_dir}/${stem}.h" "${out_dir}/${stem}.cxx"
      "${out_dir}/${stem}PubSubTypes.h" "${out_dir}/${stem}PubSubTypes.cxx")
  endforeach()
  add_custom_command(
    OUTPUT ${generated}
    COMMAND ${CMAKE_COMMAND} -E make_directory "${out_dir}"
    COMMAND ${FASTDDSGEN} -replace -cs -I "${ARG_ROOT}" -d "${out_dir}" ${inputs}
    DEPENDS ${inputs}
    COMMENT "fastddsgen ${ARG_PACKAGE}: ${ARG_FILES}"
    VERBATIM)
  add_library(${target} ${generated})
  # SYSTEM: generated code is not ours to warn about.
  target_include_directories(${target} SYSTEM PUBLIC "${out_root}")
  target_link_libraries(${target} PUBLIC fastrtps fastcdr)
endfunction()

# comap_add_program(<name> SOURCES ... DEPS ...)
# An executable of the project: every program lands in build/bin, so that
# `comap up` finds the services next to itself, and links comap::version for
# its --version.
function(comap_add_program name)
  cmake_parse_arguments(ARG "" "" "SOURCES;DEPS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE ${ARG_DEPS} comap::version)
  set_target_properties(${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY "${CMAKE_BINARY_DIR}/bin")
  comap_warnings(${name})
  install(TARGETS ${name} RUNTIME DESTINATION bin)
endfunction()
