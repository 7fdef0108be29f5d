# comap::referee: the rules of an episode (horizon, how it ends, coverage
# against the ground truth, consecutive episodes, the lockstep step barrier),
# one implementation for the in-process episode and for the simulator
# service. Core only: no DDS, no mapping, no clock of its own.
comap_add_library(referee
  SOURCES src/coverage.cpp src/rules.cpp src/step_barrier.cpp
  PUBLIC_DEPS comap::core)
