# Links libtorch: kept apart from planning_test so the classic planners' tests never load it.
comap_add_test(neural_test
  SOURCES network_test.cpp model_file_test.cpp planner_test.cpp ans_test.cpp
  DEPS comap::neural comap::episode comap::sim comap::referee
  LABELS unit)
