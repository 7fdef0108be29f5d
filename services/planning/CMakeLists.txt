# comap::planning: FMM, local planners, controller, global planners. No DDS.
# OMPL and LEMON stay private, each in one translation unit.
find_package(OpenCV REQUIRED COMPONENTS core imgproc)
find_package(ompl REQUIRED)
find_package(lemon REQUIRED)

comap_add_library(planning
  SOURCES src/fmm.cpp src/local_planner.cpp src/global_planner.cpp src/classic_planners.cpp src/assignment.cpp
          src/fleet_planner.cpp src/observation.cpp
  PUBLIC_DEPS comap::core comap::mapping
  PRIVATE_DEPS ${OpenCV_LIBS} ${OMPL_LIBRARIES} ${LEMON_LIBRARY})
target_include_directories(comap_planning SYSTEM PRIVATE ${OMPL_INCLUDE_DIRS} ${LEMON_INCLUDE_DIRS})

find_package(CLI11 REQUIRED)
# The service links comap::neural (libtorch) for the planner "neural"; the library does not.
comap_add_program(comap-planner SOURCES node/comap_planner.cpp DEPS comap::planning comap::neural comap::dds CLI11::CLI11)
