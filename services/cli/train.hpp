#pragma once
// comap train: PPO training of the neural planner's actor (comap::training),
// a new run or a resumed one, with a line of progress per update.

#include <string>
#include <vector>

#include "comap/core/config.hpp"

namespace comap::cli {

struct TrainRequest {
  Config config;                       ///< a new run's (a resumed run reads its own config.yaml)
  std::vector<std::string> overrides;  ///< --set, applied over a resumed run's config too
  std::string out;                     ///< a new run's directory
  std::string resume;                  ///< a run directory to continue; empty: a new run
  std::string init;                    ///< a model file the actor starts from (a new run only)
};

/// Runs until training.updates are done or Ctrl-C (which finishes the update
/// under way and checkpoints). Returns the process's exit status.
int run_train(const TrainRequest& request);

}  // namespace comap::cli
