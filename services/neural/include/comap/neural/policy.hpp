#pragma once
// The policy head on the actor's logits (NEURAL.md "Policy"): one categorical
// per robot over its row, sampled independently (two robots may pick the same
// frontier), log-probability and entropy summed over the real robots; and a
// deterministic choice, a linear assignment on the same logits.

#include <ATen/core/Generator.h>

#include <cstdint>
#include <vector>

#include "comap/neural/network.hpp"

namespace comap::neural {

/// A seeded CPU generator for sample().
at::Generator make_generator(std::uint64_t seed);

/// [B]: sum over real robots of log pi(actions[b, r] | row r). logits
/// [B, R, F] (ActorOutput::logits), actions [B, R] int64 (any value on
/// padded robots), robot_mask [B, R].
torch::Tensor log_prob(const torch::Tensor& logits, const torch::Tensor& actions, const torch::Tensor& robot_mask);

/// [B]: sum over real robots of the entropy of their categorical.
torch::Tensor entropy(const torch::Tensor& logits, const torch::Tensor& robot_mask);

/// [B, R] int64: each real robot's frontier drawn from its row, independently
/// of the others; 0 on padded robots. Never draws a padded frontier.
torch::Tensor sample(const torch::Tensor& logits, const torch::Tensor& robot_mask, at::Generator& generator);

/// The logits with every robot cell (a frontier node on a robot's pooled
/// cell, its own or a teammate's) masked to kMaskedScore in the rows of the
/// robots that have another frontier node: the sampled action space of
/// planning.neural_sample_robot_cells false, the goals the deterministic
/// mode chooses among.
torch::Tensor without_robot_cells(const torch::Tensor& logits, const GraphBatch& batch);

/// What a sampling policy draws from: the logits, without robot cells
/// unless `robot_cells`, divided by `temperature`
/// (planning.neural_sample_robot_cells, neural_sample_temperature).
torch::Tensor sampling_logits(const torch::Tensor& logits, const GraphBatch& batch, bool robot_cells,
                              double temperature);

/// Per graph, each robot's frontier index: a minimum-cost assignment
/// (comap::planning::min_cost_assignment, LEMON) maximising the summed logits
/// over the pairs that are reachable and inside the robot's window, so robots
/// get distinct frontiers while there are enough of those. A robot left out
/// (fewer allowed frontiers than robots) takes the best allowed frontier of
/// its row, shared if need be, or the best of its row when none is allowed.
std::vector<std::vector<int>> choose_deterministic(const torch::Tensor& logits, const GraphBatch& batch);

}  // namespace comap::neural
