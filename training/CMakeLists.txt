# comap::training: PPO for the learned global planner (libtorch, CPU, found in
# the root: cmake/ComapTorch.cmake): the learner (trainer), the rollout worker
# and the experience payload. No DDS: the nodes in node/ carry it over DDS.

find_package(ZLIB REQUIRED)
comap_add_library(training
  SOURCES src/ppo.cpp src/trainer.cpp src/ans_trainer.cpp src/rollout.cpp src/experience.cpp src/round.cpp
  PUBLIC_DEPS comap::core comap::episode comap::neural ${TORCH_LIBRARIES}
  PRIVATE_DEPS comap::plot comap::sim ZLIB::ZLIB)

# The training service's nodes: thin DDS shells over the library.
find_package(CLI11 REQUIRED)
comap_add_program(comap-trainer SOURCES node/comap_trainer.cpp DEPS comap::training comap::dds ZLIB::ZLIB CLI11::CLI11)
comap_add_program(comap-rollout SOURCES node/comap_rollout.cpp DEPS comap::training comap::dds ZLIB::ZLIB CLI11::CLI11)
