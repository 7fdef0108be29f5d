#pragma once
// comap train: PPO training of the neural planner's actor (comap::training),
// a new run or a resumed one, with a line of progress per update: in this
// process (--inproc, the default), or by a learner (comap-trainer) and N
// rollout workers (comap-rollout) over DDS on a domain of their own
// (--workers N). Both write the same run directory.

#include <cstdint>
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
  int workers{0};                      ///< rollout workers over DDS; 0: in this process
  std::uint32_t domain{0};             ///< over DDS: the domain (the caller leases a free one)
  std::string profile;                 ///< over DDS: the Fast DDS profile; empty: the default
};

/// Runs until training.updates are done or Ctrl-C (which finishes the update
/// under way and checkpoints). Returns the process's exit status.
int run_train(const TrainRequest& request);

/// The same run as comap-trainer and request.workers comap-rollout processes
/// on request.domain, their logs in the run's logs/; the learner's progress
/// is copied to stderr, and a worker that exits is started again. Ctrl-C
/// stops the learner (which checkpoints) and then the workers.
int run_train_over_dds(const TrainRequest& request);

}  // namespace comap::cli
