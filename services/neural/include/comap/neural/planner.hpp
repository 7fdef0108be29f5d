#pragma once
// The global planner "neural": NeuralCoMapping's actor on the observation of
// each planning input, its goals chosen by a linear assignment on the policy's
// logits (deterministic, the default; only frontier nodes are goals there,
// never a robot cell, or robots would stay or meet and stand for good) or
// drawn from the policy (the authors' evaluation, every candidate node
// allowed). Registered by
// register_neural_planner() (register.hpp), which the programs that may run
// it call at start: libtorch stays out of comap::planning.
//
// The planner never runs an untrained network by accident: it is built from a
// model file, and a missing or incompatible file is an error naming it.

#include <filesystem>
#include <memory>
#include <mutex>
#include <vector>

#include "comap/core/config.hpp"
#include "comap/neural/network.hpp"
#include "comap/neural/register.hpp"
#include "comap/planning/global_planner.hpp"
#include "comap/planning/observation.hpp"

namespace comap::neural {

/// The actor's graph of an observation: robots, frontier nodes (the robots'
/// own cells among them), history nodes, distances and window masks, in the
/// observation's node order. Cells are pooled (row = y, col = x).
Graph graph_of(const planning::Observation& observation);

/// The goals of a choice (per robot, an index into observation.frontier_nodes):
/// a frontier node's own position, or for a robot cell (the robot stays, or
/// goes where another robot stands) that pooled cell's centre. A robot that
/// can reach no frontier node gets no goal, with the reason.
planning::Assignment assignment_of(const planning::PlanningInput& input, const planning::Observation& observation,
                                   const std::vector<int>& choice);

/// The inverse of assignment_of, for learning another planner's choices: per
/// robot, the index into observation.frontier_nodes of the goal `assignment`
/// gave it. That is the frontier node whose pooled cell is nearest the
/// goal's among the nodes the deterministic mode may choose for the robot
/// (a frontier node, not a robot cell, reachable and inside its window);
/// -1 for a robot with no goal or no such node.
std::vector<int> choice_of(const planning::Observation& observation, const planning::Assignment& assignment);

/// The shipped model: models/neuralcomapping.pt beside the programs
/// (<bin>/../share/comap/models) or in the source tree. Throws comap::Exception
/// (kNotFound) naming the places looked at when there is none.
std::filesystem::path default_model_file();

struct NeuralPlannerOptions {
  std::filesystem::path model;    ///< empty: default_model_file()
  bool sample{false};             ///< draw from the policy instead of the linear assignment
  bool sample_robot_cells{true};  ///< a drawn goal may be a robot cell (without_robot_cells())
  double sample_temperature{1.0}; ///< the drawn logits divided by it (sampling_logits())
  planning::ObservationOptions observation;
  /// planning.neural_model, neural_sample, neural_sample_robot_cells,
  /// neural_sample_temperature, the observation's options.
  static NeuralPlannerOptions from(const Config& config);
};

class NeuralPlanner final : public PolicyPlanner {
 public:
  /// Loads the model file; throws comap::Exception naming the file and what
  /// was expected (model_file.hpp).
  explicit NeuralPlanner(NeuralPlannerOptions options);
  /// Plans with a given actor (shared, e.g. the one being trained); it is
  /// only read.
  NeuralPlanner(Actor actor, NeuralPlannerOptions options);

  std::string name() const override { return "neural"; }
  planning::Assignment plan(const planning::PlanningInput& input) const override;
  /// One batched forward pass for all the inputs.
  std::vector<planning::Assignment> plan_all(const std::vector<const planning::PlanningInput*>& inputs) const override;
  /// What its observation reads (planning::field_horizon_m): about 20 m.
  float field_horizon_m() const override { return planning::field_horizon_m(options_.observation); }
  const NeuralPlannerOptions& options() const { return options_; }

  std::uint32_t policy_version() const override;
  void use_policy(const std::vector<std::uint8_t>& model_file, std::uint32_t version, const std::string& what) override;
  /// Its model file's (a policy pushed later must have the same).
  std::string architecture() const override;

 private:
  /// The actor plans use now (a handle: a plan keeps the one it started with).
  Actor actor() const;

  NeuralPlannerOptions options_;
  mutable std::mutex mutex_;  // guards actor_ and version_ against use_policy
  /// libtorch's forward() is not const; it only reads the weights
  /// (network.hpp), so plans on several threads may share the actor.
  Actor actor_;
  std::uint32_t version_{0};
};

}  // namespace comap::neural
