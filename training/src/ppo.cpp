#include "comap/training/ppo.hpp"

#include <algorithm>
#include <cmath>
#include <numeric>

#include "comap/core/result.hpp"

namespace comap::training {

Advantages gae(const std::vector<float>& rewards, const std::vector<float>& values, float bootstrap, bool terminated,
               double gamma, double lambda, const std::vector<float>& periods) {
  if (rewards.size() != values.size())
    throw Exception(ErrorCode::kInvalidArgument, "gae: " + std::to_string(rewards.size()) + " rewards for " +
                                                     std::to_string(values.size()) + " values");
  if (!periods.empty() && periods.size() != rewards.size())
    throw Exception(ErrorCode::kInvalidArgument, "gae: " + std::to_string(periods.size()) + " periods for " +
                                                     std::to_string(rewards.size()) + " rewards");
  const std::size_t n = rewards.size();
  Advantages out;
  out.advantages.assign(n, 0.0f);
  out.returns.assign(n, 0.0f);
  double next_value = terminated ? 0.0 : bootstrap;
  double running = 0.0;
  for (std::size_t k = n; k-- > 0;) {
    const double discount = periods.empty() ? gamma : std::pow(gamma, static_cast<double>(periods[k]));
    const double delta = rewards[k] + discount * next_value - values[k];
    running = delta + discount * lambda * running;
    out.advantages[k] = static_cast<float>(running);
    out.returns[k] = static_cast<float>(running + values[k]);
    next_value = values[k];
  }
  return out;
}

torch::Tensor normalise_advantages(const torch::Tensor& advantages, const torch::Tensor& valid) {
  const torch::Tensor mask = valid.to(advantages.dtype());
  const torch::Tensor count = mask.sum().clamp_min(1.0);
  const torch::Tensor mean = (advantages * mask).sum() / count;
  const torch::Tensor var = ((advantages - mean).pow(2) * mask).sum() / count;
  return (advantages - mean) / (var.sqrt() + 1e-5) * mask;
}

RoundTargets round_targets(const std::vector<EpisodeReturns>& episodes, const std::vector<float>& estimates,
                           const TrainingConfig& t) {
  std::vector<float> advantages, returns, old_values, old_log_probs;
  std::size_t next = 0;
  for (const EpisodeReturns& e : episodes) {
    const std::size_t n = e.log_probs.size();
    if (next + n + (e.bootstrapped ? 1 : 0) > estimates.size())
      throw Exception(ErrorCode::kInvalidArgument, "round_targets: " + std::to_string(estimates.size()) +
                                                       " estimates for more decisions and bootstraps");
    const std::vector<float> values(estimates.begin() + static_cast<std::ptrdiff_t>(next),
                                    estimates.begin() + static_cast<std::ptrdiff_t>(next + n));
    next += n;
    const float bootstrap = e.bootstrapped ? estimates[next++] : 0.0F;
    if (n == 0) continue;
    e.rewards->resize(n, 0.0F);
    if (e.periods) e.periods->resize(n, 1.0F);
    const Advantages a = gae(*e.rewards, values, bootstrap, e.terminated, t.gamma, t.gae_lambda,
                             e.periods ? *e.periods : std::vector<float>{});
    advantages.insert(advantages.end(), a.advantages.begin(), a.advantages.end());
    returns.insert(returns.end(), a.returns.begin(), a.returns.end());
    old_values.insert(old_values.end(), values.begin(), values.end());
    old_log_probs.insert(old_log_probs.end(), e.log_probs.begin(), e.log_probs.end());
  }
  RoundTargets out;
  if (returns.empty()) return out;
  const auto n = static_cast<int64_t>(returns.size());
  out.advantages = normalise_advantages(torch::tensor(advantages), torch::ones({n}, torch::kBool));
  out.returns = torch::tensor(returns);
  out.old_values = torch::tensor(old_values);
  out.old_log_probs = torch::tensor(old_log_probs);
  const double var_ret = out.returns.var(false).item<double>();
  out.explained_variance =
      var_ret > 0 ? 1.0 - (out.returns - out.old_values).var(false).item<double>() / var_ret : 0.0;
  return out;
}

namespace {
torch::Tensor value_loss(const Minibatch& b, double clip) {
  if (clip == 0) return 0.5 * (b.value - b.returns).pow(2).mean();
  const torch::Tensor value_clipped = b.old_value + (b.value - b.old_value).clamp(-clip, clip);
  return 0.5 * torch::max((b.value - b.returns).pow(2), (value_clipped - b.returns).pow(2)).mean();
}
}  // namespace

PpoLoss ppo_loss(const Minibatch& b, const TrainingConfig& config) {
  const double clip = config.clip;
  const torch::Tensor ratio = (b.log_prob - b.old_log_prob).exp();
  const torch::Tensor unclipped = ratio * b.advantages;
  const torch::Tensor clipped = ratio.clamp(1.0 - clip, 1.0 + clip) * b.advantages;
  PpoLoss loss;
  loss.policy = -torch::min(unclipped, clipped).mean();
  loss.value = value_loss(b, config.value_clip);
  loss.entropy = b.entropy.mean();
  loss.total = config.value_coef * loss.value + loss.policy - config.entropy_coef * loss.entropy;
  torch::NoGradGuard no_grad;
  loss.approx_kl = (b.old_log_prob - b.log_prob).mean().item<double>();
  loss.clip_fraction = ((ratio - 1.0).abs() > clip).to(torch::kFloat).mean().item<double>();
  return loss;
}

PpoLoss imitation_loss(const Minibatch& b, const TrainingConfig& config) {
  PpoLoss loss;
  loss.policy = -b.log_prob.mean();
  loss.value = value_loss(b, config.value_clip);
  loss.entropy = b.entropy.mean();
  loss.total = config.value_coef * loss.value + loss.policy - config.entropy_coef * loss.entropy;
  return loss;
}

torch::Tensor flat_gradient(const std::vector<torch::Tensor>& parameters) {
  torch::NoGradGuard no_grad;
  std::vector<torch::Tensor> flat;
  for (const auto& p : parameters)
    flat.push_back(p.grad().defined() ? p.grad().reshape(-1).to(torch::kFloat64)
                                      : torch::zeros({p.numel()}, torch::kFloat64));
  return flat.empty() ? torch::zeros({0}, torch::kFloat64) : torch::cat(flat);
}

double cosine(const torch::Tensor& a, const torch::Tensor& b) {
  if (a.numel() != b.numel())
    throw Exception(ErrorCode::kInvalidArgument, "cosine: " + std::to_string(a.numel()) + " against " +
                                                     std::to_string(b.numel()) + " values");
  const double norms = a.norm().item<double>() * b.norm().item<double>();
  return norms > 0 ? a.dot(b).item<double>() / norms : 0.0;
}

double gradient_cosine(const std::vector<std::size_t>& samples_per_episode, std::size_t piece,
                       const std::function<torch::Tensor(const std::vector<std::int64_t>&)>& loss_of,
                       const std::vector<torch::Tensor>& parameters) {
  const std::size_t episodes = samples_per_episode.size();
  std::vector<std::int64_t> halves[2];
  std::int64_t next = 0;
  for (std::size_t k = 0; k < episodes; ++k)
    for (std::size_t i = 0; i < samples_per_episode[k]; ++i) halves[k < episodes / 2 ? 0 : 1].push_back(next++);
  if (halves[0].empty() || halves[1].empty()) return 0.0;
  const auto zero = [&] {
    for (const auto& p : parameters)
      if (p.grad().defined()) p.mutable_grad().zero_();
  };
  piece = std::max<std::size_t>(1, piece);
  torch::Tensor gradient[2];
  for (int h = 0; h < 2; ++h) {
    zero();
    const auto& half = halves[h];
    for (std::size_t at = 0; at < half.size(); at += piece) {
      const auto begin = half.begin() + static_cast<std::ptrdiff_t>(at);
      const auto end = begin + static_cast<std::ptrdiff_t>(std::min(piece, half.size() - at));
      const std::vector<std::int64_t> part(begin, end);
      (loss_of(part) * (static_cast<double>(part.size()) / static_cast<double>(half.size()))).backward();
    }
    gradient[h] = flat_gradient(parameters);
  }
  zero();
  return cosine(gradient[0], gradient[1]);
}

std::vector<std::vector<std::int64_t>> minibatches(std::int64_t samples, int count, Rng& rng) {
  if (samples < 0 || count < 1)
    throw Exception(ErrorCode::kInvalidArgument, "minibatches: " + std::to_string(samples) + " samples in " +
                                                     std::to_string(count) + " minibatches");
  std::vector<std::int64_t> order(static_cast<std::size_t>(samples));
  std::iota(order.begin(), order.end(), 0);
  for (std::size_t i = order.size(); i > 1; --i)  // Fisher-Yates on comap's own RNG: the same on every machine
    std::swap(order[i - 1], order[static_cast<std::size_t>(rng.uniform_int(0, static_cast<std::int64_t>(i) - 1))]);
  const std::int64_t k = std::min<std::int64_t>(count, samples);
  std::vector<std::vector<std::int64_t>> out(static_cast<std::size_t>(k));
  for (std::int64_t i = 0; i < samples; ++i) out[static_cast<std::size_t>(i % k)].push_back(order[static_cast<std::size_t>(i)]);
  return out;
}

}  // namespace comap::training
