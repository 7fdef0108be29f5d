find_package(nlohmann_json REQUIRED)
find_package(OpenCV REQUIRED COMPONENTS core imgcodecs)
comap_add_test(episode_test
  SOURCES behaviour_test.cpp decentralised_test.cpp episode_test.cpp environment_test.cpp figures_test.cpp
  DEPS comap::episode nlohmann_json::nlohmann_json ${OpenCV_LIBS}
  LABELS unit)
