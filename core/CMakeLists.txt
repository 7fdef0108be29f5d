# comap::core: the shared vocabulary. No DDS, no heavy headers.
find_package(yaml-cpp REQUIRED)
find_package(spdlog REQUIRED)

comap_add_library(core
  SOURCES src/config.cpp src/ids.cpp src/log.cpp src/memory.cpp src/map_codec.cpp src/occupancy_map.cpp src/paths.cpp src/result.cpp src/rng.cpp src/scene.cpp
  PUBLIC_DEPS spdlog::spdlog
  PRIVATE_DEPS yaml-cpp)

# comap::version: what --version prints. A library of its own, linked by the
# programs only, so that a new commit rebuilds one file and relinks the
# programs, not every test.
set(build_info "${CMAKE_CURRENT_BINARY_DIR}/generated/build_info.hpp")
add_custom_target(comap_build_info
  COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${PROJECT_SOURCE_DIR} -DVERSION=${PROJECT_VERSION} -DOUT=${build_info}
          -P ${PROJECT_SOURCE_DIR}/cmake/ComapBuildInfo.cmake
  BYPRODUCTS ${build_info}
  COMMENT "build info: version and git commit"
  VERBATIM)
comap_add_library(version SOURCES src/version.cpp)
target_include_directories(comap_version PRIVATE "${CMAKE_CURRENT_BINARY_DIR}/generated")
add_dependencies(comap_version comap_build_info)
