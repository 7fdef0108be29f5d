# comap::training: PPO for the learned global planner (libtorch, CPU, found in
# the root: cmake/ComapTorch.cmake) over the in-process episodes. No DDS.

comap_add_library(training
  SOURCES src/ppo.cpp src/trainer.cpp
  PUBLIC_DEPS comap::core comap::episode comap::neural ${TORCH_LIBRARIES}
  PRIVATE_DEPS comap::plot comap::sim)
