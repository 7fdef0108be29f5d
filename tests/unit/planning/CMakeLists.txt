comap_add_test(planning_test
  SOURCES fmm_test.cpp local_planner_test.cpp global_planner_test.cpp observation_test.cpp
  DEPS comap::planning comap::sim comap::referee
  LABELS unit)
