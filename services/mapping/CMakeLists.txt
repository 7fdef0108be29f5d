# comap::mapping: depth -> occupancy, fusion, frontiers, wire encoding. No DDS.
# PCL stays private and in one translation unit (mapper.cpp) to keep builds quick.
find_package(PCL 1.13 REQUIRED COMPONENTS common)
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs)
find_package(spdlog REQUIRED)

comap_add_library(mapping
  SOURCES src/mapper.cpp src/frontiers.cpp src/map_image.cpp src/state_file.cpp
  PUBLIC_DEPS comap::core
  PRIVATE_DEPS ${PCL_LIBRARIES} ${OpenCV_LIBS})
target_include_directories(comap_mapping SYSTEM PRIVATE ${PCL_INCLUDE_DIRS})
target_compile_definitions(comap_mapping PRIVATE ${PCL_DEFINITIONS})

find_package(CLI11 REQUIRED)
comap_add_program(comap-mapping SOURCES node/comap_mapping.cpp DEPS comap::mapping comap::dds CLI11::CLI11)
