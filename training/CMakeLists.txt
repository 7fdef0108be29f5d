# comap::training: PPO for the learned global planner (libtorch, CPU, found in
# the root: cmake/ComapTorch.cmake): the learner (trainer), the rollout worker
# and the experience payload. No DDS: the nodes in node/ carry it over DDS.

find_package(ZLIB REQUIRED)
comap_add_library(training
  SOURCES src/ppo.cpp src/trainer.cpp src/rollout.cpp src/experience.cpp
  PUBLIC_DEPS comap::core comap::episode comap::neural ${TORCH_LIBRARIES}
  PRIVATE_DEPS comap::plot comap::sim ZLIB::ZLIB)
