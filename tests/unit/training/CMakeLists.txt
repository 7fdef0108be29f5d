comap_add_test(training_test
  SOURCES ppo_test.cpp trainer_test.cpp rollout_test.cpp ans_trainer_test.cpp
  DEPS comap::training comap::plot comap::sim
  LABELS unit)
