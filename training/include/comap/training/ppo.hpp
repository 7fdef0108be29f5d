#pragma once
// PPO's arithmetic, apart from any network: advantages by GAE over one
// episode's decisions, the clipped losses of a minibatch, the minibatches.
// The numbers are the authors' (NEURAL.md, config `training:`); the loss is
// the one of the PPO they build on (ikostrikov's pytorch-a2c-ppo-acktr):
//   value_coef x 0.5 max((v - R)², (v_clipped - R)²) + clipped surrogate - entropy_coef x H,
// v_clipped within training.value_clip of its old estimate (0: unclipped).

#include <torch/torch.h>

#include <cstdint>
#include <functional>
#include <vector>

#include "comap/core/config.hpp"
#include "comap/core/rng.hpp"

namespace comap::training {

struct Advantages {
  std::vector<float> advantages;  ///< one per decision
  std::vector<float> returns;     ///< advantage + value: the critic's target
};

/// GAE over the decisions k = 0..N-1 of one episode: rewards[k] is what the
/// action at decision k earned (the reward of the next decision), values[k]
/// the critic's estimate at k. `terminated`: exploration finished, nothing
/// follows; otherwise (the horizon, or a rollout cut short) the return is
/// bootstrapped from `bootstrap`, the estimate after the last action, since
/// the horizon is not part of the task (the authors: done only when
/// exploration finishes).
///
/// `periods[k]`: how long the action at k lasted, in planning periods (its
/// steps / planning.global_period_steps); the next decision's value is
/// discounted by gamma^periods[k], so gamma is per period of time, not per
/// decision (empty: 1 each, gamma per decision). In comap's MDP a robot that
/// reaches its goal or gives up is replanned at once, so decisions come at
/// uneven times: discounted per decision, an action that brings the next
/// decision sooner (a robot sent to its own cell is idle the next step)
/// discounts all that follows sooner, and with a time penalty in every step
/// that alone makes it look good. In the paper's MDP (a decision every 25
/// steps) the two are the same.
Advantages gae(const std::vector<float>& rewards, const std::vector<float>& values, float bootstrap, bool terminated,
               double gamma, double lambda, const std::vector<float>& periods = {});

/// One collected episode as PPO's targets need it.
struct EpisodeReturns {
  std::vector<float>* rewards{nullptr};  ///< one per decision once targets are made (a missing last one: 0)
  /// How long each decision's action lasted, in planning periods (gae()),
  /// padded like the rewards with 1; none: gamma per decision.
  std::vector<float>* periods{nullptr};
  std::vector<float> log_probs;          ///< of the actions at collection, one per decision
  bool bootstrapped{false};              ///< cut after a decision: an estimate follows its decisions'
  bool terminated{false};
};

/// The targets of a round's decisions, in episode then decision order.
struct RoundTargets {
  torch::Tensor advantages;  ///< GAE, normalised over the round
  torch::Tensor returns, old_values, old_log_probs;
  /// Of the returns by the critic's estimates at collection.
  double explained_variance{0};
  std::int64_t size() const { return returns.defined() ? returns.size(0) : 0; }
};

/// GAE for every episode from `estimates`: per episode its decisions'
/// values, then its bootstrap value if it has one. Pads a short rewards list
/// with 0 (a decision whose period never closed earns nothing). Throws
/// comap::Exception when the estimates do not add up.
RoundTargets round_targets(const std::vector<EpisodeReturns>& episodes, const std::vector<float>& estimates,
                           const TrainingConfig& config);

/// Normalised to zero mean and unit deviation over the samples where `valid`
/// is true; the others come out 0.
torch::Tensor normalise_advantages(const torch::Tensor& advantages, const torch::Tensor& valid);

/// One minibatch's samples: what the policy and the critic give now, and what
/// they gave when the samples were collected. All 1-D over the same samples.
struct Minibatch {
  torch::Tensor log_prob, old_log_prob;  ///< of the action taken (summed over robots)
  torch::Tensor entropy;                 ///< of the policy at each sample
  torch::Tensor value, old_value, returns;
  torch::Tensor advantages;              ///< normalised
};

struct PpoLoss {
  torch::Tensor total;        ///< what backward() runs on
  torch::Tensor policy;       ///< the clipped surrogate (to minimise)
  torch::Tensor value;        ///< 0.5 x the clipped squared error
  torch::Tensor entropy;      ///< the mean entropy
  double approx_kl{0};        ///< mean(old - new log-probability)
  double clip_fraction{0};    ///< share of samples whose ratio left [1 - clip, 1 + clip]
};

PpoLoss ppo_loss(const Minibatch& batch, const TrainingConfig& config);

/// Behaviour cloning (training.teacher): the negative log-likelihood of the
/// teacher's actions in place of the clipped surrogate, batch.log_prob being
/// theirs (summed over the robots that have one); the value and entropy terms
/// are ppo_loss's. approx_kl and clip_fraction stay 0: no ratio is taken.
PpoLoss imitation_loss(const Minibatch& batch, const TrainingConfig& config);

/// The gradients now in `parameters`, one flat float64 vector; a parameter
/// without a gradient counts as zeros.
torch::Tensor flat_gradient(const std::vector<torch::Tensor>& parameters);

/// The cosine of two flat gradients; 0 when either is zero. Of the actor's
/// gradients from two halves of a round's episodes, at the same weights
/// (UpdateRecord::gradient_cosine): near 1 both halves pull the actor the
/// same way; near 0 each pulls its own, and the update follows noise, which
/// normalised advantages and Adam still turn into full steps.
double cosine(const torch::Tensor& a, const torch::Tensor& b);

/// cosine() of the gradients of `parameters` from the first and the second
/// half of a round's episodes (`samples_per_episode`, their samples in that
/// order), at the same weights: each half's mean loss backpropagated in
/// pieces of at most `piece` samples by `loss_of(indices)` (a piece's mean
/// loss). 0 with fewer than 2 episodes. Leaves `parameters`' gradients zero.
double gradient_cosine(const std::vector<std::size_t>& samples_per_episode, std::size_t piece,
                       const std::function<torch::Tensor(const std::vector<std::int64_t>&)>& loss_of,
                       const std::vector<torch::Tensor>& parameters);

/// A seeded permutation of [0, samples) cut into `count` minibatches of
/// nearly equal size (never an empty one: fewer when there are fewer samples).
std::vector<std::vector<std::int64_t>> minibatches(std::int64_t samples, int count, Rng& rng);

}  // namespace comap::training
