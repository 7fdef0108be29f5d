#pragma once
// comap policy push: a model file to the learned planners of a running fleet,
// on train/policy. Each takes it between two steps, so its next planning
// cycle plans with it (comap-planner).

#include <cstdint>
#include <string>

namespace comap::cli {

struct PolicyPush {
  std::string file;              ///< a model file (comap train's model.pt, models/*.pt)
  std::uint32_t version{1};      ///< planners take only a version newer than theirs (a model file's own is 0)
  std::uint32_t domain{0};
  std::string profile;
  double wait_s{10};             ///< for a planner to match, then for every matched one to acknowledge
};

/// Checks the file loads, publishes it, waits for the planners. Returns the
/// exit status: 1 when no planner followed train/policy within wait_s.
int run_policy_push(const PolicyPush& push);

}  // namespace comap::cli
