comap_add_test(referee_test
  SOURCES coverage_test.cpp rules_test.cpp step_barrier_test.cpp
  DEPS comap::referee comap::sim
  LABELS unit)
