#include "comap/neural/policy.hpp"

#include <ATen/CPUGeneratorImpl.h>

#include <algorithm>
#include <limits>
#include <string>

#include "comap/core/result.hpp"
#include "comap/planning/assignment.hpp"

namespace comap::neural {

at::Generator make_generator(std::uint64_t seed) { return at::make_generator<at::CPUGeneratorImpl>(seed); }

namespace {

void expect_logits(const torch::Tensor& logits, const torch::Tensor& robot_mask, const char* where) {
  if (logits.dim() != 3 || robot_mask.dim() != 2 || robot_mask.size(0) != logits.size(0) ||
      robot_mask.size(1) != logits.size(1))
    throw Exception(ErrorCode::kInvalidArgument, std::string(where) + ": logits must be [B, R, F] and robot_mask [B, R], got " +
                                                     std::to_string(logits.dim()) + "-d logits and " +
                                                     std::to_string(robot_mask.dim()) + "-d mask of other sizes");
}

}  // namespace

torch::Tensor log_prob(const torch::Tensor& logits, const torch::Tensor& actions, const torch::Tensor& robot_mask) {
  expect_logits(logits, robot_mask, "log_prob");
  const auto safe_actions = actions.masked_fill(~robot_mask, 0).unsqueeze(-1);
  const auto per_robot = logits.log_softmax(-1).gather(-1, safe_actions).squeeze(-1);  // [B, R]
  return per_robot.masked_fill(~robot_mask, 0).sum(1);
}

torch::Tensor entropy(const torch::Tensor& logits, const torch::Tensor& robot_mask) {
  expect_logits(logits, robot_mask, "entropy");
  // Masked logits are finite (kMaskedScore), so p * log p is 0 * finite = 0.
  const auto log_p = logits.log_softmax(-1);
  const auto per_robot = -(log_p.exp() * log_p).sum(-1);
  return per_robot.masked_fill(~robot_mask, 0).sum(1);
}

torch::Tensor sample(const torch::Tensor& logits, const torch::Tensor& robot_mask, at::Generator& generator) {
  expect_logits(logits, robot_mask, "sample");
  const int64_t B = logits.size(0), R = logits.size(1), F = logits.size(2);
  const auto probs = logits.detach().softmax(-1).reshape({B * R, F});
  const auto drawn = at::multinomial(probs, 1, false, generator).view({B, R});
  return drawn.masked_fill(~robot_mask, 0);
}

torch::Tensor without_robot_cells(const torch::Tensor& logits, const GraphBatch& batch) {
  expect_logits(logits, batch.robot_mask, "without_robot_cells");
  // Robots and frontier nodes of one cell have the same normalised row and
  // column: node_input() computes both from the same integers.
  const auto robot_at = batch.robots.slice(2, 0, 2).unsqueeze(2);    // [B, R, 1, 2]
  const auto node_at = batch.frontiers.slice(2, 0, 2).unsqueeze(1);  // [B, 1, F, 2]
  const auto on_robot = (robot_at == node_at).all(-1) & batch.robot_mask.unsqueeze(2);
  const auto pairs = batch.pair_mask();
  auto blocked = on_robot.any(1, true).expand_as(pairs) & pairs;
  blocked = blocked & (pairs & ~blocked).any(-1, true);  // a row of robot cells only stays as it is
  return logits.masked_fill(blocked, kMaskedScore);
}

torch::Tensor sampling_logits(const torch::Tensor& logits, const GraphBatch& batch, bool robot_cells,
                              double temperature) {
  if (!(temperature > 0))
    throw Exception(ErrorCode::kInvalidArgument,
                    "sampling_logits: temperature " + std::to_string(temperature) + ", expected > 0");
  const torch::Tensor drawn_from = robot_cells ? logits : without_robot_cells(logits, batch);
  return temperature == 1 ? drawn_from : drawn_from / temperature;
}

std::vector<std::vector<int>> choose_deterministic(const torch::Tensor& logits, const GraphBatch& batch) {
  expect_logits(logits, batch.robot_mask, "choose_deterministic");
  const auto scores = logits.detach().to(torch::kCPU, torch::kFloat64).contiguous();
  const auto allowed = (~batch.unreachable & ~batch.outside_window).contiguous();
  const auto sa = scores.accessor<double, 3>();
  const auto aa = allowed.accessor<bool, 3>();
  const auto rc = batch.robot_counts.accessor<int64_t, 1>();
  const auto fc = batch.frontier_counts.accessor<int64_t, 1>();
  std::vector<std::vector<int>> out(static_cast<std::size_t>(logits.size(0)));
  for (int64_t b = 0; b < logits.size(0); ++b) {
    const int R = static_cast<int>(rc[b]), F = static_cast<int>(fc[b]);
    // Costs >= 0 (what min_cost_assignment expects): best allowed score - score.
    double best = -std::numeric_limits<double>::infinity();
    for (int r = 0; r < R; ++r)
      for (int f = 0; f < F; ++f)
        if (aa[b][r][f]) best = std::max(best, sa[b][r][f]);
    std::vector<std::vector<double>> cost(static_cast<std::size_t>(R), std::vector<double>(F, planning::kForbidden));
    for (int r = 0; r < R; ++r)
      for (int f = 0; f < F; ++f)
        if (aa[b][r][f]) cost[r][f] = best - sa[b][r][f];
    std::vector<int> choice = planning::min_cost_assignment(cost);
    for (int r = 0; r < R; ++r) {
      if (choice[r] >= 0) continue;
      // The best allowed frontier of its row if it has one, else the best of the row.
      int arg = -1;
      for (int f = 0; f < F; ++f) {
        const bool better = arg < 0 || (aa[b][r][f] && !aa[b][r][arg]) ||
                            (aa[b][r][f] == aa[b][r][arg] && sa[b][r][f] > sa[b][r][arg]);
        if (better) arg = f;
      }
      choice[r] = arg;
    }
    out[static_cast<std::size_t>(b)] = std::move(choice);
  }
  return out;
}

}  // namespace comap::neural
