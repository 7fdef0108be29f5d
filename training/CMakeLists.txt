# comap::training: PPO for the learned global planner (libtorch, CPU, found in
# the root: cmake/ComapTorch.cmake). No DDS.

comap_add_library(training
  SOURCES src/ppo.cpp
  PUBLIC_DEPS comap::core ${TORCH_LIBRARIES})
