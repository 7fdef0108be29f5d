# comap::core: the shared vocabulary. No DDS, no heavy headers.
find_package(yaml-cpp REQUIRED)
find_package(spdlog REQUIRED)

comap_add_library(core
  SOURCES src/config.cpp src/ids.cpp src/log.cpp src/memory.cpp src/map_codec.cpp src/occupancy_map.cpp src/result.cpp src/rng.cpp src/scene.cpp
  PUBLIC_DEPS spdlog::spdlog
  PRIVATE_DEPS yaml-cpp)
