#pragma once
// What a program that may run the planner "neural" needs of it, without
// compiling libtorch's headers (they change how other libraries print values:
// CLI11's --help lost its "=[]" defaults when comap.cpp included them).

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "comap/core/config.hpp"
#include "comap/planning/global_planner.hpp"

namespace comap::neural {

/// Registers the learned planners with the global planner registry (both need
/// weights): "neural" (built from planning.neural_model) and the ANS
/// baselines "ans-cen" and "ans-decen" (planning.ans_model and
/// planning.ans_decen_model, ans.hpp); a second call does nothing.
void register_neural_planner();

/// A learned planner whose policy can be replaced while it plans: the
/// planning service takes a newer policy from train/policy this way, and the
/// plans after the call use it.
class PolicyPlanner : public planning::GlobalPlanner {
 public:
  /// The version of the policy it plans with; 0 for its model file's.
  virtual std::uint32_t policy_version() const = 0;
  /// Plans with the model in `model_file` (a model file's bytes,
  /// neural/model_file.hpp) from now on, as `version`. Throws
  /// comap::Exception naming `what` and what was expected for data that is
  /// no model file, another format version or another architecture; the
  /// policy it had stays. Safe while plans run on other threads.
  virtual void use_policy(const std::vector<std::uint8_t>& model_file, std::uint32_t version,
                          const std::string& what) = 0;
  /// The architecture its policies must have (a PolicyUpdate's field).
  virtual std::string architecture() const = 0;
};

/// The planner "neural" from the config (planning.neural_model, ...), as a
/// PolicyPlanner. Throws as the registry's factory does.
std::shared_ptr<PolicyPlanner> make_policy_planner(const Config& config);

}  // namespace comap::neural
