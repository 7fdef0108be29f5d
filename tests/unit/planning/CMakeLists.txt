comap_add_test(planning_test
  SOURCES fmm_test.cpp
  DEPS comap::planning
  LABELS unit)
