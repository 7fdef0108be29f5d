find_package(nlohmann_json REQUIRED)
comap_add_test(view_unit_test
  SOURCES foxglove_test.cpp channels_test.cpp
  DEPS comap::view nlohmann_json::nlohmann_json
  LABELS unit)
