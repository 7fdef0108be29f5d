comap_add_test(training_test
  SOURCES ppo_test.cpp
  DEPS comap::training
  LABELS unit)
