#pragma once
// The NeuralCoMapping actor (the multiplex GNN, Sinkhorn and the masks) and
// two critics, in libtorch, faithful to NEURAL.md "Network". Tensors are
// float32 or float64 (call .to(torch::kFloat64) on a module for a double
// precision gradient check); every batched operation carries padding masks,
// so a batch of graphs of different sizes gives each graph exactly what it
// would get alone.
//
// Threads: libtorch's intra-op pool is process-wide; set
// torch::set_num_threads deliberately (1 in a rollout thread; with OpenBLAS
// also its own pool, which torch's count does not reach: see
// bench/bench_neural.cpp). Grad mode is thread-local: wrap inference in
// torch::NoGradGuard or c10::InferenceMode. forward() only reads the weights
// (no buffers, no dropout), so threads may share one module for inference
// while nobody trains it.

#include <torch/nn/module.h>
#include <torch/nn/modules/container/sequential.h>
#include <torch/nn/modules/conv.h>
#include <torch/nn/modules/linear.h>
#include <torch/nn/pimpl.h>

#include <string>
#include <vector>

#include "comap/neural/graph.hpp"

namespace comap::neural {

/// Masked-out scores: large and finite, never -inf (an -inf logit turns the
/// entropy and its gradient into NaN).
inline constexpr double kMaskedScore = -1e9;

/// B graphs padded to the largest of each node set. Masks are bool, true for
/// a real node. Features are float32 unless converted with to().
struct GraphBatch {
  torch::Tensor robots;               ///< [B, R, 4] node inputs (node_input())
  torch::Tensor robot_mask;           ///< [B, R]
  torch::Tensor frontiers;            ///< [B, F, 4]
  torch::Tensor frontier_mask;        ///< [B, F]
  torch::Tensor history_robots;       ///< [B, P, 4] (P may be 0)
  torch::Tensor history_robot_mask;   ///< [B, P]
  torch::Tensor history_goals;        ///< [B, G, 4] (G may be 0)
  torch::Tensor history_goal_mask;    ///< [B, G]
  torch::Tensor distance;             ///< [B, R, F] 5 m units, capped at 4; 0 where padded
  torch::Tensor unreachable;          ///< [B, R, F] bool: distance > 2
  torch::Tensor outside_window;       ///< [B, R, F] bool
  torch::Tensor robot_counts;         ///< [B] int64: true R of each graph
  torch::Tensor frontier_counts;      ///< [B] int64: true F of each graph

  int64_t size() const { return robots.size(0); }
  /// [B, R, F] bool: a real robot and a real frontier.
  torch::Tensor pair_mask() const;
  /// The same batch with floating tensors converted to `dtype`.
  GraphBatch to(torch::Dtype dtype) const;
};

/// Validates every graph (validate(), named "graph i") and pads them into one
/// batch. Throws comap::Exception for an empty list or a bad graph.
GraphBatch make_batch(const std::vector<Graph>& graphs);

/// Where the robot-frontier affinity that enters Sinkhorn comes from: the
/// method, or one of the two ablations of the paper's Table 4 (the authors'
/// `--ablation` 2 and 1).
enum class Affinity {
  kLearned,          ///< the last cross layer's logits over robot, frontier and the encoded distance (the method)
  kGeodesic,         ///< 2 / (geodesic distance in 5 m units + 0.001): no network before Sinkhorn, only its dustbin score is learned
  kNodeCorrelation,  ///< MLP_64-32-1 over each robot's and frontier's final descriptors, all six layers run
  /// comap's own, not the paper's: a softened geodesic affinity,
  /// 0.2 / (d + 0.5), plus a learned gate (0 at the start) times the
  /// method's: an untrained actor plans by geodesic distance, and PPO learns
  /// a correction to it.
  kGeodesicResidual,
};
const char* to_string(Affinity affinity);
/// "learned", "geodesic" or "node-correlation"; throws comap::Exception
/// (kInvalidArgument) naming `what` and the valid names for another.
Affinity affinity_from(const std::string& name, const std::string& what);

/// What the actor is; saved with its weights (model_file.hpp).
struct ActorConfig {
  bool use_history{true};      ///< the history-robot and history-goal node sets
  int sinkhorn_iterations{5};  ///< the authors' 5
  Affinity affinity{Affinity::kLearned};
  /// The architecture name written into a model file, e.g.
  /// "neuralcomapping-mgnn d32 sscscs h4 history sinkhorn5" (an ablated
  /// affinity adds " affinity-geodesic" or " affinity-node-correlation").
  std::string architecture() const;
  /// The config whose architecture() is `architecture`; throws
  /// comap::Exception (kInvalidArgument) naming `what` for a name this build
  /// does not know.
  static ActorConfig from_architecture(const std::string& architecture, const std::string& what);
};

/// A stack of linear layers with ReLU between them (none after the last),
/// the authors' kernel-1 Conv1d MLP on [..., C] tensors.
torch::nn::Sequential make_mlp(const std::vector<int64_t>& channels, bool zero_last_bias);

/// 4-head dot-product attention (head dim 8, interleaved head split: channel
/// c belongs to head c mod 4, scores scaled by 1/sqrt(8)), 32x32 projections
/// and merge.
class MultiHeadAttentionImpl : public torch::nn::Module {
 public:
  MultiHeadAttentionImpl();
  /// query [B, N, 32], source [B, M, 32], source_mask [B, M] (undefined:
  /// no padding) -> [B, N, 32].
  torch::Tensor forward(const torch::Tensor& query, const torch::Tensor& source, const torch::Tensor& source_mask);

 private:
  torch::nn::Linear query_{nullptr}, key_{nullptr}, value_{nullptr}, merge_{nullptr};
};
TORCH_MODULE(MultiHeadAttention);

/// A self-type propagation: desc + MLP_64-64-32(cat(desc, attention message)).
/// Returns only the update (the caller adds it, after computing every update
/// of the layer from the same descriptors).
class SelfPropagationImpl : public torch::nn::Module {
 public:
  SelfPropagationImpl();
  torch::Tensor forward(const torch::Tensor& desc, const torch::Tensor& source, const torch::Tensor& source_mask);

 private:
  MultiHeadAttention attention_{nullptr};
  torch::nn::Sequential update_{nullptr};
};
TORCH_MODULE(SelfPropagation);

/// The cross (robot <-> frontier) propagation: the logit of query i and key j
/// is MLP_96-32-1(cat(q_i, k_j, edge_ij)), softmax over the keys, and the
/// message is the weighted sum of the key descriptors themselves.
class CrossPropagationImpl : public torch::nn::Module {
 public:
  CrossPropagationImpl();
  struct Output {
    torch::Tensor update;  ///< [B, N, 32]
    torch::Tensor logits;  ///< [B, N, M] raw, before the key mask
  };
  /// desc [B, N, 32], source [B, M, 32], edge [B, N, M, 32], source_mask
  /// [B, M] (undefined: no padding).
  Output forward(const torch::Tensor& desc, const torch::Tensor& source, const torch::Tensor& edge,
                 const torch::Tensor& source_mask);
  /// Only the raw logits [B, N, M] (what the last cross layer contributes).
  torch::Tensor logits(const torch::Tensor& desc, const torch::Tensor& source, const torch::Tensor& edge);

 private:
  torch::nn::Linear logit_hidden_{nullptr}, logit_out_{nullptr};
  torch::nn::Sequential update_{nullptr};
};
TORCH_MODULE(CrossPropagation);

/// Everything the actor computes for a batch.
struct ActorOutput {
  /// [B, R, F] the policy's logits: Sinkhorn output plus the masks, x15;
  /// kMaskedScore on padding. One categorical per robot row.
  torch::Tensor logits;
  /// [B, R, F] the raw robot->frontier logits of the last cross layer.
  torch::Tensor affinity;
  /// [B, R + 1, F + 1] log of the Sinkhorn coupling times (R + F), dustbin
  /// row and column last (after the padding); kMaskedScore-like on padding.
  torch::Tensor transport;
};

/// The actor of NEURAL.md: shared node encoder 4-32-64-128-256-32, edge
/// encoder 1-32-32, six propagation layers (self, cross, self, cross, self,
/// cross), history sets exchanging plain attention with robots / frontiers,
/// affinity, robot-axis log-softmax, log-domain Sinkhorn with a learnable
/// dustbin (init 1.0), masks and x15. As in the authors' model, the last
/// cross layer's update MLP and the history layers 4 and 5 reach no output
/// (the affinity comes from the descriptors entering the last layer): they
/// are kept, so the parameter count matches, but never computed. With the
/// node-correlation affinity they are, and a score MLP is added; with the
/// geodesic one the actor holds only the dustbin score.
class ActorImpl : public torch::nn::Module {
 public:
  explicit ActorImpl(ActorConfig config = {});
  ActorOutput forward(const GraphBatch& batch);
  const ActorConfig& config() const { return config_; }

 private:
  /// [B, R, F] the robot->frontier affinity from the multiplex GNN.
  torch::Tensor gnn_affinity(const GraphBatch& batch);

  ActorConfig config_;
  torch::nn::Sequential node_encoder_{nullptr}, edge_encoder_{nullptr};
  std::vector<SelfPropagation> self_layers_;    // layers 0, 2, 4
  std::vector<CrossPropagation> cross_layers_;  // layers 1, 3, 5
  std::vector<SelfPropagation> history_robot_layers_, history_goal_layers_;  // one per layer
  torch::nn::Linear score_hidden_{nullptr}, score_out_{nullptr};  // node correlation only
  torch::Tensor residual_gate_;                                    // geodesic residual only
  torch::Tensor bin_score_;
};
TORCH_MODULE(Actor);

/// Log-domain Sinkhorn with a dustbin row and column scored `bin_score`
/// (the authors' log_optimal_transport). scores [B, R, F]; each real robot and
/// frontier has mass 1/(R+F), the dustbin row F/(R+F), the dustbin column
/// R/(R+F), with each graph's true R and F. Returns [B, R + 1, F + 1]: the log
/// coupling plus log(R + F), dustbins last; padded entries stay near
/// kMaskedScore. The last half-iteration normalises the columns, so they meet
/// their marginals exactly and the rows approach theirs with the iterations.
torch::Tensor log_optimal_transport(const torch::Tensor& scores, const torch::Tensor& bin_score,
                                    const torch::Tensor& robot_mask, const torch::Tensor& frontier_mask,
                                    int iterations);

/// Which critic.
enum class CriticKind {
  kAuthors,  ///< conv 6-64 k6 s2, 64-128 k6 s2, 128-128 k5, 128-64 k6 s2, 64-16 k5 (padding 2 each), 3600-512-256-1
  kLight,    ///< conv 6-16 k5 s2, 16-32 k3 s2, 32-32 k3 s2, 32-16 k3 s2, 1024-128-1
};
const char* to_string(CriticKind kind);

/// Pooled channels the critics read: obstacle, frontier, robots, trajectory,
/// explored, ground-truth explorable.
inline constexpr int kCriticChannels = 6;

/// A value network over [B, 6, 120, 120] pooled channels -> [B] (value minus
/// 1.5, as the authors').
class CriticImpl : public torch::nn::Module {
 public:
  explicit CriticImpl(CriticKind kind = CriticKind::kAuthors);
  torch::Tensor forward(const torch::Tensor& channels);
  CriticKind kind() const { return kind_; }

 private:
  CriticKind kind_;
  torch::nn::Sequential net_{nullptr};
};
TORCH_MODULE(Critic);

/// Number of scalar parameters of a module.
int64_t parameter_count(const torch::nn::Module& module);

}  // namespace comap::neural
