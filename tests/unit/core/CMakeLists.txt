comap_add_test(core_test
  SOURCES pose2_test.cpp grid_map_test.cpp config_test.cpp rng_test.cpp result_test.cpp depth_mm_test.cpp ids_test.cpp
  DEPS comap::core
  LABELS unit)
target_compile_definitions(core_test PRIVATE COMAP_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
