# comap::training: PPO for the learned global planner (libtorch, CPU). No DDS.
find_package(Torch REQUIRED)

comap_add_library(training
  SOURCES src/ppo.cpp
  PUBLIC_DEPS comap::core ${TORCH_LIBRARIES})
