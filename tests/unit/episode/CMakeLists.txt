find_package(nlohmann_json REQUIRED)
comap_add_test(episode_test
  SOURCES episode_test.cpp
  DEPS comap::episode nlohmann_json::nlohmann_json
  LABELS unit)
