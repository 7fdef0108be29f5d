#include "comap/neural/network.hpp"

#include <torch/nn/modules/activation.h>

#include <cmath>
#include <iterator>
#include <limits>
#include <sstream>
#include <string>
#include <vector>

#include "comap/core/result.hpp"

namespace comap::neural {

namespace {

constexpr int64_t kDim = 32;     // descriptor size D
constexpr int64_t kHeads = 4;    // self-attention heads
constexpr int64_t kHeadDim = kDim / kHeads;
constexpr int kLayers = 6;       // self, cross, self, cross, self, cross (N_l = 3)
constexpr double kWindowPenalty = 40;       // s_min - 40 outside the robot's window
constexpr double kUnreachablePenalty = 20;  // s_min - 20 unreachable
constexpr double kLogitScale = 15;
// The geodesic residual's prior, 0.2 / (d + 0.5): a softened 2 / (d + 0.001).
// The ablation's own scale leaves a sampled policy nothing to explore: its
// first training updates drew with 0.1-0.4 nats of entropy (3 robots) and
// ran every episode to the training horizon at 18-76 % coverage, as did
// smaller scales with the small offset (the robot's own cell at d = 0 then
// outweighs everything) and scales of 0.2-1 with an offset of 0.2; this
// one drew with 3.9-4.7 nats and explored 99 %, and its deterministic plans
// before training took 413.3 steps on the Gibson-like suite (the geodesic
// ablation trained: 420.0, CoScan 395.4).
constexpr double kResidualPriorScale = 0.2;
constexpr double kResidualPriorOffset = 0.5;
constexpr double kValueOffset = 1.5;

std::string shape_of(const torch::Tensor& t) {
  if (!t.defined()) return "undefined";
  std::string s = "[";
  for (int64_t i = 0; i < t.dim(); ++i) s += (i ? ", " : "") + std::to_string(t.size(i));
  return s + "]";
}

void expect(bool ok, const std::string& message) {
  if (!ok) throw Exception(ErrorCode::kInvalidArgument, message);
}

void expect_shape(const torch::Tensor& t, const char* name, std::vector<int64_t> shape) {
  bool ok = t.defined() && t.dim() == static_cast<int64_t>(shape.size());
  for (std::size_t i = 0; ok && i < shape.size(); ++i) ok = shape[i] < 0 || t.size(static_cast<int64_t>(i)) == shape[i];
  std::string want = "[";
  for (std::size_t i = 0; i < shape.size(); ++i) want += (i ? ", " : "") + (shape[i] < 0 ? std::string("*") : std::to_string(shape[i]));
  expect(ok, std::string("GraphBatch.") + name + ": shape " + shape_of(t) + ", expected " + want + "]");
}

}  // namespace

// ---------------------------------------------------------------- GraphBatch

torch::Tensor GraphBatch::pair_mask() const { return robot_mask.unsqueeze(2) & frontier_mask.unsqueeze(1); }

GraphBatch GraphBatch::to(torch::Dtype dtype) const {
  GraphBatch b = *this;
  for (torch::Tensor* t : {&b.robots, &b.frontiers, &b.history_robots, &b.history_goals, &b.distance}) *t = t->to(dtype);
  return b;
}

GraphBatch make_batch(const std::vector<Graph>& graphs) {
  expect(!graphs.empty(), "make_batch: no graph given");
  int64_t R = 0, F = 0, P = 0, G = 0;
  for (std::size_t i = 0; i < graphs.size(); ++i) {
    const std::string name = "graph " + std::to_string(i);
    validate(graphs[i], name.c_str());
    R = std::max<int64_t>(R, graphs[i].robots.size());
    F = std::max<int64_t>(F, graphs[i].frontiers.size());
    P = std::max<int64_t>(P, graphs[i].history_robots.size());
    G = std::max<int64_t>(G, graphs[i].history_goals.size());
  }
  const auto B = static_cast<int64_t>(graphs.size());
  GraphBatch b;
  auto nodes = [&](int64_t n) { return torch::zeros({B, n, 4}); };
  auto mask = [&](int64_t n) { return torch::zeros({B, n}, torch::kBool); };
  b.robots = nodes(R), b.frontiers = nodes(F), b.history_robots = nodes(P), b.history_goals = nodes(G);
  b.robot_mask = mask(R), b.frontier_mask = mask(F), b.history_robot_mask = mask(P), b.history_goal_mask = mask(G);
  b.distance = torch::zeros({B, R, F});
  b.unreachable = torch::zeros({B, R, F}, torch::kBool);
  b.outside_window = torch::zeros({B, R, F}, torch::kBool);
  b.robot_counts = torch::zeros({B}, torch::kInt64);
  b.frontier_counts = torch::zeros({B}, torch::kInt64);
  auto fill = [](torch::Tensor& x, torch::Tensor& m, int64_t i, const std::vector<Cell>& cells, NodeKind kind) {
    auto xa = x.accessor<float, 3>();
    auto ma = m.accessor<bool, 2>();
    for (std::size_t n = 0; n < cells.size(); ++n) {
      const NodeInput in = node_input(cells[n], kind);
      for (int c = 0; c < 4; ++c) xa[i][static_cast<int64_t>(n)][c] = in.values[c];
      ma[i][static_cast<int64_t>(n)] = true;
    }
  };
  auto da = b.distance.accessor<float, 3>();
  auto ua = b.unreachable.accessor<bool, 3>();
  auto oa = b.outside_window.accessor<bool, 3>();
  for (int64_t i = 0; i < B; ++i) {
    const Graph& g = graphs[static_cast<std::size_t>(i)];
    fill(b.robots, b.robot_mask, i, g.robots, NodeKind::kRobot);
    fill(b.frontiers, b.frontier_mask, i, g.frontiers, NodeKind::kFrontier);
    fill(b.history_robots, b.history_robot_mask, i, g.history_robots, NodeKind::kHistoryRobot);
    fill(b.history_goals, b.history_goal_mask, i, g.history_goals, NodeKind::kHistoryGoal);
    b.robot_counts[i] = g.robot_count();
    b.frontier_counts[i] = g.frontier_count();
    for (int r = 0; r < g.robot_count(); ++r)
      for (int f = 0; f < g.frontier_count(); ++f) {
        da[i][r][f] = std::min(g.distance[static_cast<std::size_t>(r) * g.frontiers.size() + f], kDistanceCap);
        ua[i][r][f] = unreachable(g, r, f);
        oa[i][r][f] = outside_window(g, r, f);
      }
  }
  return b;
}

const char* to_string(Affinity affinity) {
  switch (affinity) {
    case Affinity::kLearned: return "learned";
    case Affinity::kGeodesic: return "geodesic";
    case Affinity::kNodeCorrelation: return "node-correlation";
    case Affinity::kGeodesicResidual: return "geodesic-residual";
  }
  return "?";
}

Affinity affinity_from(const std::string& name, const std::string& what) {
  for (Affinity a : {Affinity::kLearned, Affinity::kGeodesic, Affinity::kNodeCorrelation, Affinity::kGeodesicResidual})
    if (name == to_string(a)) return a;
  throw Exception(ErrorCode::kInvalidArgument, what + ": unknown affinity '" + name +
                                                   "', expected learned, geodesic, node-correlation or geodesic-residual");
}

std::string ActorConfig::architecture() const {
  std::string a = std::string("neuralcomapping-mgnn d32 sscscs h4 ") + (use_history ? "history" : "no-history") +
                  " sinkhorn" + std::to_string(sinkhorn_iterations);
  // The method's name stays as it always was, so its model files still load.
  if (affinity != Affinity::kLearned) a += std::string(" affinity-") + to_string(affinity);
  return a;
}

ActorConfig ActorConfig::from_architecture(const std::string& architecture, const std::string& what) {
  // "neuralcomapping-mgnn d32 sscscs h4 HISTORY sinkhornN [affinity-NAME]",
  // taken apart and accepted only if it is written back the same.
  std::istringstream words(architecture);
  std::vector<std::string> w{std::istream_iterator<std::string>(words), std::istream_iterator<std::string>()};
  ActorConfig c;
  try {
    if (w.size() >= 6 && w[5].rfind("sinkhorn", 0) == 0) {
      c.use_history = w[4] == "history";
      c.sinkhorn_iterations = std::stoi(w[5].substr(8));
      if (w.size() == 7 && w[6].rfind("affinity-", 0) == 0) c.affinity = affinity_from(w[6].substr(9), what);
      if (c.sinkhorn_iterations >= 1 && c.architecture() == architecture) return c;
    }
  } catch (const std::exception&) {
  }
  throw Exception(ErrorCode::kInvalidArgument,
                  what + " holds architecture '" + architecture + "', which this build does not know; expected '" +
                      ActorConfig{}.architecture() + "' or an ablation of it (comap train's training.actor_affinity, "
                      "training.actor_history)");
}

// ---------------------------------------------------------------- layers

torch::nn::Sequential make_mlp(const std::vector<int64_t>& channels, bool zero_last_bias) {
  torch::nn::Sequential mlp;
  for (std::size_t i = 1; i < channels.size(); ++i) {
    torch::nn::Linear layer(channels[i - 1], channels[i]);
    if (i + 1 == channels.size() && zero_last_bias) {
      torch::NoGradGuard no_grad;
      layer->bias.zero_();
    }
    mlp->push_back(layer);
    if (i + 1 < channels.size()) mlp->push_back(torch::nn::ReLU());
  }
  return mlp;
}

MultiHeadAttentionImpl::MultiHeadAttentionImpl()
    : query_(register_module("query", torch::nn::Linear(kDim, kDim))),
      key_(register_module("key", torch::nn::Linear(kDim, kDim))),
      value_(register_module("value", torch::nn::Linear(kDim, kDim))),
      merge_(register_module("merge", torch::nn::Linear(kDim, kDim))) {}

torch::Tensor MultiHeadAttentionImpl::forward(const torch::Tensor& query, const torch::Tensor& source,
                                              const torch::Tensor& source_mask) {
  const int64_t B = query.size(0), N = query.size(1), M = source.size(1);
  // [B, N, 32] -> [B, N, 8, 4]: channel c = d * 4 + h, so head h = c mod 4
  // (the authors' view(1, dim, heads, N)); then heads first.
  auto split = [&](const torch::Tensor& x, int64_t n) { return x.view({B, n, kHeadDim, kHeads}).permute({0, 3, 1, 2}); };
  const auto q = split(query_(query), N), k = split(key_(source), M), v = split(value_(source), M);
  // 1/sqrt(8) applied to the queries: the same scores, on N x 32 values instead of 4 x N x M.
  auto scores = torch::matmul(q * (1 / std::sqrt(static_cast<double>(kHeadDim))), k.transpose(-1, -2));  // [B, 4, N, M]
  if (source_mask.defined()) scores = scores.masked_fill(~source_mask.view({B, 1, 1, M}), kMaskedScore);
  const auto message = torch::matmul(scores.softmax(-1), v);  // [B, 4, N, 8]
  return merge_(message.permute({0, 2, 3, 1}).reshape({B, N, kDim}));
}

SelfPropagationImpl::SelfPropagationImpl()
    : attention_(register_module("attention", MultiHeadAttention())),
      update_(register_module("update", make_mlp({2 * kDim, 2 * kDim, kDim}, true))) {}

torch::Tensor SelfPropagationImpl::forward(const torch::Tensor& desc, const torch::Tensor& source,
                                           const torch::Tensor& source_mask) {
  return update_->forward(torch::cat({desc, attention_(desc, source, source_mask)}, -1));
}

CrossPropagationImpl::CrossPropagationImpl()
    : logit_hidden_(register_module("logit_hidden", torch::nn::Linear(3 * kDim, kDim))),
      logit_out_(register_module("logit_out", torch::nn::Linear(kDim, 1))),
      update_(register_module("update", make_mlp({2 * kDim, 2 * kDim, kDim}, true))) {}

torch::Tensor CrossPropagationImpl::logits(const torch::Tensor& desc, const torch::Tensor& source,
                                           const torch::Tensor& edge) {
  // The first layer of MLP_96-32-1 on cat(q_i, k_j, e_ij) is W_q q_i + W_k k_j
  // + W_e e_ij + b: project each part once instead of building the N x M x 96
  // concatenation (the same function, far fewer operations).
  const auto& w = logit_hidden_->weight;  // [32, 96]: query, key, edge columns
  const auto hq = torch::matmul(desc, w.narrow(1, 0, kDim).t());         // [B, N, 32]
  const auto hk = torch::matmul(source, w.narrow(1, kDim, kDim).t());    // [B, M, 32]
  const auto he = torch::matmul(edge, w.narrow(1, 2 * kDim, kDim).t());  // [B, N, M, 32]
  const auto hidden = torch::relu(he + hq.unsqueeze(2) + hk.unsqueeze(1) + logit_hidden_->bias);
  return logit_out_(hidden).squeeze(-1);  // [B, N, M]
}

CrossPropagationImpl::Output CrossPropagationImpl::forward(const torch::Tensor& desc, const torch::Tensor& source,
                                                           const torch::Tensor& edge,
                                                           const torch::Tensor& source_mask) {
  auto raw = logits(desc, source, edge);
  const auto prob = (source_mask.defined() ? raw.masked_fill(~source_mask.unsqueeze(1), kMaskedScore) : raw).softmax(-1);
  // The message is the weighted sum of the key descriptors themselves.
  const auto message = torch::matmul(prob, source);
  return {update_->forward(torch::cat({desc, message}, -1)), raw};
}

// ---------------------------------------------------------------- Sinkhorn

torch::Tensor log_optimal_transport(const torch::Tensor& scores, const torch::Tensor& bin_score,
                                    const torch::Tensor& robot_mask, const torch::Tensor& frontier_mask,
                                    int iterations) {
  const int64_t B = scores.size(0), R = scores.size(1), F = scores.size(2);
  const auto dtype = scores.scalar_type();
  const auto robots = robot_mask.sum(1).to(dtype), frontiers = frontier_mask.sum(1).to(dtype);  // true R, F
  const auto norm = -(robots + frontiers).log();                                                 // [B]
  const auto alpha = bin_score.to(dtype);
  auto couplings = torch::cat({torch::cat({scores, alpha.expand({B, R, 1})}, 2),
                               torch::cat({alpha.expand({B, 1, F}), alpha.expand({B, 1, 1})}, 2)},
                              1);
  const auto dustbin = torch::ones({B, 1}, robot_mask.options());
  const auto row_valid = torch::cat({robot_mask, dustbin}, 1), col_valid = torch::cat({frontier_mask, dustbin}, 1);
  couplings = couplings.masked_fill(~(row_valid.unsqueeze(2) & col_valid.unsqueeze(1)), kMaskedScore);
  const auto log_mu = torch::cat({norm.unsqueeze(1).expand({B, R}), (frontiers.log() + norm).unsqueeze(1)}, 1);
  const auto log_nu = torch::cat({norm.unsqueeze(1).expand({B, F}), (robots.log() + norm).unsqueeze(1)}, 1);
  auto u = torch::zeros_like(log_mu), v = torch::zeros_like(log_nu);
  for (int i = 0; i < iterations; ++i) {
    // Padded rows and columns keep a zero potential: their couplings stay at
    // kMaskedScore and add exp(-1e9) = 0 to every real row and column.
    u = (log_mu - torch::logsumexp(couplings + v.unsqueeze(1), 2)).masked_fill(~row_valid, 0);
    v = (log_nu - torch::logsumexp(couplings + u.unsqueeze(2), 1)).masked_fill(~col_valid, 0);
  }
  return couplings + u.unsqueeze(2) + v.unsqueeze(1) - norm.view({B, 1, 1});
}

// ---------------------------------------------------------------- actor

ActorImpl::ActorImpl(ActorConfig config) : config_(config) {
  expect(config_.sinkhorn_iterations >= 1,
         "ActorConfig.sinkhorn_iterations: " + std::to_string(config_.sinkhorn_iterations) + ", expected >= 1");
  // Registered last (the order of parameters() is the optimiser state's in a checkpoint).
  auto register_bin_score = [this] { bin_score_ = register_parameter("bin_score", torch::tensor(1.0)); };
  if (config_.affinity == Affinity::kGeodesic) {  // nothing else reaches Sinkhorn
    register_bin_score();
    return;
  }
  node_encoder_ = register_module("node_encoder", make_mlp({4, 32, 64, 128, 256, kDim}, true));
  edge_encoder_ = register_module("edge_encoder", make_mlp({1, kDim, kDim}, false));
  for (int l = 0; l < kLayers; ++l) {
    const std::string name = "layer" + std::to_string(l);
    if (l % 2 == 0)
      self_layers_.push_back(register_module(name, SelfPropagation()));
    else
      cross_layers_.push_back(register_module(name, CrossPropagation()));
    if (config_.use_history) {
      history_robot_layers_.push_back(register_module("history_robot" + std::to_string(l), SelfPropagation()));
      history_goal_layers_.push_back(register_module("history_goal" + std::to_string(l), SelfPropagation()));
    }
  }
  if (config_.affinity == Affinity::kNodeCorrelation) {
    // The authors' score_layer, MLP_64-32-1 on cat(robot, frontier).
    score_hidden_ = register_module("score_hidden", torch::nn::Linear(2 * kDim, kDim));
    score_out_ = register_module("score_out", torch::nn::Linear(kDim, 1));
  }
  if (config_.affinity == Affinity::kGeodesicResidual)
    residual_gate_ = register_parameter("residual_gate", torch::zeros({}));
  register_bin_score();
}

torch::Tensor ActorImpl::gnn_affinity(const GraphBatch& batch) {
  const int64_t B = batch.size(), R = batch.robots.size(1), F = batch.frontiers.size(1);
  const auto dtype = batch.robots.scalar_type();

  // Every node set through the shared encoder in one call.
  const int64_t P = batch.history_robots.size(1), G = batch.history_goals.size(1);
  std::vector<torch::Tensor> inputs = {batch.frontiers, batch.robots};
  if (config_.use_history) inputs.insert(inputs.end(), {batch.history_robots, batch.history_goals});
  const auto encoded = node_encoder_->forward(torch::cat(inputs, 1));
  auto frontiers = encoded.narrow(1, 0, F), robots = encoded.narrow(1, F, R);
  const auto edge = edge_encoder_->forward(batch.distance.unsqueeze(-1));  // [B, R, F, 32]
  const auto edge_t = edge.transpose(1, 2);                                 // [B, F, R, 32]
  // An empty history set is skipped: per graph, through a 0/1 factor on what
  // it would send (its padded nodes hold nothing to attend to).
  const bool with_robot_history = config_.use_history && batch.history_robots.size(1) > 0;
  const bool with_goal_history = config_.use_history && batch.history_goals.size(1) > 0;
  torch::Tensor history_robots, history_goals, has_robot_history, has_goal_history;
  if (with_robot_history) {
    history_robots = encoded.narrow(1, F + R, P);
    has_robot_history = batch.history_robot_mask.any(1).to(dtype).view({B, 1, 1});
  }
  if (with_goal_history) {
    history_goals = encoded.narrow(1, F + R + P, G);
    has_goal_history = batch.history_goal_mask.any(1).to(dtype).view({B, 1, 1});
  }
  // Attention masks only where there is padding (a lone graph has none).
  auto padding = [](const torch::Tensor& mask) { return mask.all().item<bool>() ? torch::Tensor() : mask; };
  const auto frontier_keys = padding(batch.frontier_mask), robot_keys = padding(batch.robot_mask);
  const auto history_robot_keys = with_robot_history ? padding(batch.history_robot_mask) : torch::Tensor();
  const auto history_goal_keys = with_goal_history ? padding(batch.history_goal_mask) : torch::Tensor();

  // With the learned affinity the last cross layer's logits are the output:
  // its updates reach nothing. With node correlation every layer counts.
  const bool learned = config_.affinity == Affinity::kLearned || config_.affinity == Affinity::kGeodesicResidual;
  for (int l = 0; l < kLayers; ++l) {
    // Every update of a layer comes from the descriptors entering it.
    torch::Tensor d_frontiers, d_robots, d_history_robots, d_history_goals;
    if (l % 2 == 0) {
      auto& layer = self_layers_[l / 2];
      d_frontiers = layer(frontiers, frontiers, frontier_keys);
      d_robots = layer(robots, robots, robot_keys);
      // History nodes updated here reach an output only through a cross
      // layer before the last.
      const bool history_is_read = !learned || l + 2 < kLayers;
      if (with_robot_history && history_is_read)
        d_history_robots = history_robot_layers_[l](history_robots, history_robots, history_robot_keys);
      if (with_goal_history && history_is_read)
        d_history_goals = history_goal_layers_[l](history_goals, history_goals, history_goal_keys);
    } else if (learned && l == kLayers - 1) {
      // The affinity is all the last layer gives: its updates (and the
      // history updates of layers 4 and 5) reach no output, so they are not
      // computed. The authors' model has these parameters too; they never
      // get a gradient.
      return cross_layers_.back()->logits(robots, frontiers, edge);
    } else {
      auto& layer = cross_layers_[l / 2];
      d_frontiers = layer(frontiers, robots, edge_t, robot_keys).update;
      d_robots = layer(robots, frontiers, edge, frontier_keys).update;
      // History nodes updated in the last layer reach nothing (node correlation reads robots and frontiers).
      const bool history_is_read = l + 1 < kLayers;
      if (with_robot_history) {
        if (history_is_read) d_history_robots = history_robot_layers_[l](history_robots, robots, robot_keys);
        d_robots = d_robots + has_robot_history * history_robot_layers_[l](robots, history_robots, history_robot_keys);
      }
      if (with_goal_history) {
        if (history_is_read) d_history_goals = history_goal_layers_[l](history_goals, frontiers, frontier_keys);
        d_frontiers =
            d_frontiers + has_goal_history * history_goal_layers_[l](frontiers, history_goals, history_goal_keys);
      }
    }
    frontiers = frontiers + d_frontiers;
    robots = robots + d_robots;
    if (d_history_robots.defined()) history_robots = history_robots + d_history_robots;
    if (d_history_goals.defined()) history_goals = history_goals + d_history_goals;
  }
  // Node correlation (the authors' ablation 1): MLP_64-32-1 on cat(r_i, f_j),
  // its first layer projected per node set as in CrossPropagation::logits.
  const auto& w = score_hidden_->weight;  // [32, 64]: robot, frontier columns
  const auto hr = torch::matmul(robots, w.narrow(1, 0, kDim).t());        // [B, R, 32]
  const auto hf = torch::matmul(frontiers, w.narrow(1, kDim, kDim).t());  // [B, F, 32]
  return score_out_(torch::relu(hr.unsqueeze(2) + hf.unsqueeze(1) + score_hidden_->bias)).squeeze(-1);
}

ActorOutput ActorImpl::forward(const GraphBatch& batch) {
  const int64_t B = batch.size(), R = batch.robots.size(1), F = batch.frontiers.size(1);
  expect(B >= 1 && R >= 1 && F >= 1, "GraphBatch: robots " + shape_of(batch.robots) + ", frontiers " +
                                         shape_of(batch.frontiers) + ", expected at least one graph, robot and frontier");
  expect_shape(batch.robots, "robots", {B, R, 4});
  expect_shape(batch.frontiers, "frontiers", {B, F, 4});
  expect_shape(batch.robot_mask, "robot_mask", {B, R});
  expect_shape(batch.frontier_mask, "frontier_mask", {B, F});
  expect_shape(batch.distance, "distance", {B, R, F});
  expect_shape(batch.unreachable, "unreachable", {B, R, F});
  expect_shape(batch.outside_window, "outside_window", {B, R, F});
  expect_shape(batch.history_robots, "history_robots", {B, -1, 4});
  expect_shape(batch.history_goals, "history_goals", {B, -1, 4});
  expect_shape(batch.history_robot_mask, "history_robot_mask", {B, batch.history_robots.size(1)});
  expect_shape(batch.history_goal_mask, "history_goal_mask", {B, batch.history_goals.size(1)});
  const auto dtype = batch.robots.scalar_type();
  torch::Tensor affinity;
  switch (config_.affinity) {
    case Affinity::kGeodesic:  // the authors' ablation 2: 2 / (d + 1e-3) on the same capped 5 m units
      affinity = 2 / (batch.distance + 1e-3);
      break;
    case Affinity::kGeodesicResidual:
      affinity = kResidualPriorScale / (batch.distance + kResidualPriorOffset) + residual_gate_ * gnn_affinity(batch);
      break;
    case Affinity::kLearned:
    case Affinity::kNodeCorrelation:
      affinity = gnn_affinity(batch);
      break;
  }

  // Log-softmax over the robot axis (padded robots excluded), then Sinkhorn.
  const auto log_assign = affinity.masked_fill(~batch.robot_mask.unsqueeze(2), kMaskedScore).log_softmax(1);
  ActorOutput out;
  out.affinity = affinity;
  out.transport = log_optimal_transport(log_assign, bin_score_, batch.robot_mask, batch.frontier_mask,
                                        config_.sinkhorn_iterations);
  const auto scores = out.transport.narrow(1, 0, R).narrow(2, 0, F);
  const auto pairs = batch.pair_mask();
  constexpr double kInf = std::numeric_limits<double>::infinity();
  // s_min = min - max over each graph's real part.
  const auto s_min = scores.masked_fill(~pairs, kInf).amin({1, 2}) - scores.masked_fill(~pairs, -kInf).amax({1, 2});
  const auto s = s_min.view({B, 1, 1});
  const auto masked = scores + (s - kWindowPenalty) * batch.outside_window.to(dtype) +
                      (s - kUnreachablePenalty) * batch.unreachable.to(dtype);
  out.logits = (masked * kLogitScale).masked_fill(~pairs, kMaskedScore);
  return out;
}

// ---------------------------------------------------------------- critics

const char* to_string(CriticKind kind) { return kind == CriticKind::kAuthors ? "authors" : "light"; }

CriticImpl::CriticImpl(CriticKind kind) : kind_(kind) {
  namespace nn = torch::nn;
  auto conv = [](int64_t in, int64_t out, int64_t k, int64_t stride, int64_t pad) {
    return nn::Conv2d(nn::Conv2dOptions(in, out, k).stride(stride).padding(pad));
  };
  nn::Sequential net;
  if (kind == CriticKind::kAuthors) {
    // 120 -> 60 -> 30 -> 30 -> 15 -> 15: 16 x 15 x 15 = 3600 (padding 2 on
    // every conv as in the authors' code; without it 120 does not give 3600).
    net->push_back(conv(kCriticChannels, 64, 6, 2, 2)), net->push_back(nn::ReLU());
    net->push_back(conv(64, 128, 6, 2, 2)), net->push_back(nn::ReLU());
    net->push_back(conv(128, 128, 5, 1, 2)), net->push_back(nn::ReLU());
    net->push_back(conv(128, 64, 6, 2, 2)), net->push_back(nn::ReLU());
    net->push_back(conv(64, 16, 5, 1, 2)), net->push_back(nn::ReLU());
    net->push_back(nn::Flatten());
    net->push_back(nn::Linear(3600, 512)), net->push_back(nn::ReLU());
    net->push_back(nn::Linear(512, 256)), net->push_back(nn::ReLU());
    net->push_back(nn::Linear(256, 1));
  } else {
    // 120 -> 60 -> 30 -> 15 -> 8: 16 x 8 x 8 = 1024, ~50x fewer multiply-adds.
    net->push_back(conv(kCriticChannels, 16, 5, 2, 2)), net->push_back(nn::ReLU());
    net->push_back(conv(16, 32, 3, 2, 1)), net->push_back(nn::ReLU());
    net->push_back(conv(32, 32, 3, 2, 1)), net->push_back(nn::ReLU());
    net->push_back(conv(32, 16, 3, 2, 1)), net->push_back(nn::ReLU());
    net->push_back(nn::Flatten());
    net->push_back(nn::Linear(1024, 128)), net->push_back(nn::ReLU());
    net->push_back(nn::Linear(128, 1));
  }
  net_ = register_module("net", net);
}

torch::Tensor CriticImpl::forward(const torch::Tensor& channels) {
  expect(channels.dim() == 4 && channels.size(1) == kCriticChannels && channels.size(2) == kPooledSize &&
             channels.size(3) == kPooledSize,
         std::string("Critic (") + to_string(kind_) + "): input " + shape_of(channels) + ", expected [B, " +
             std::to_string(kCriticChannels) + ", " + std::to_string(kPooledSize) + ", " + std::to_string(kPooledSize) + "]");
  return net_->forward(channels).squeeze(-1) - kValueOffset;
}

int64_t parameter_count(const torch::nn::Module& module) {
  int64_t n = 0;
  for (const auto& p : module.parameters()) n += p.numel();
  return n;
}

}  // namespace comap::neural
