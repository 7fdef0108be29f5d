comap_add_test(sim_test
  SOURCES scene_generator_test.cpp map_loader_test.cpp scene_source_test.cpp camera_test.cpp fleet_sim_test.cpp
  DEPS comap::sim
  LABELS unit)
