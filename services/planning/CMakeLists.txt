# comap::planning: FMM, local planners, controller, global planners. No DDS.
find_package(OpenCV REQUIRED COMPONENTS core imgproc)

comap_add_library(planning
  SOURCES src/fmm.cpp
  PUBLIC_DEPS comap::core
  PRIVATE_DEPS ${OpenCV_LIBS})
