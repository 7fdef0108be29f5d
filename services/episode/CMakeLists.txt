# comap::episode: whole episodes in process (sim + mapping + planning) and
# the evaluation harness. No DDS.
find_package(nlohmann_json REQUIRED)
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs)

comap_add_library(episode
  SOURCES src/behaviour.cpp src/episode.cpp src/environments.cpp src/eval.cpp src/figures.cpp
  PUBLIC_DEPS comap::sim comap::mapping comap::planning comap::referee
  PRIVATE_DEPS comap::plot nlohmann_json::nlohmann_json ${OpenCV_LIBS})
