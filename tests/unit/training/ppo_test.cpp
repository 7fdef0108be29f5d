// PPO's arithmetic: GAE against its definition, the clipped losses, the
// minibatches, and the loss falling on a fixed synthetic batch.
#include "comap/training/ppo.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <set>

#include "comap/core/result.hpp"

namespace comap::training {
namespace {

/// A_k = sum over l of (γλ)^l δ_{k+l}, straight from the definition.
std::vector<double> gae_by_definition(const std::vector<float>& r, const std::vector<float>& v, double next_after_last,
                                      double g, double l) {
  const std::size_t n = r.size();
  std::vector<double> delta(n), a(n, 0.0);
  for (std::size_t k = 0; k < n; ++k) delta[k] = r[k] + g * (k + 1 < n ? v[k + 1] : next_after_last) - v[k];
  for (std::size_t k = 0; k < n; ++k)
    for (std::size_t j = k; j < n; ++j) a[k] += std::pow(g * l, static_cast<double>(j - k)) * delta[j];
  return a;
}

TEST(Gae, MatchesItsDefinitionTerminatedAndBootstrappedAtTheHorizon) {
  const std::vector<float> rewards{1.0f, 0.0f, -0.5f, 2.0f}, values{0.5f, 0.4f, 0.3f, 0.2f};
  const double g = 0.9, l = 0.8;
  const auto done = gae(rewards, values, 7.0f, true, g, l);
  const auto cut = gae(rewards, values, 7.0f, false, g, l);
  const auto want_done = gae_by_definition(rewards, values, 0.0, g, l);
  const auto want_cut = gae_by_definition(rewards, values, 7.0, g, l);
  for (std::size_t k = 0; k < rewards.size(); ++k) {
    EXPECT_NEAR(done.advantages[k], want_done[k], 1e-5) << k;
    EXPECT_NEAR(cut.advantages[k], want_cut[k], 1e-5) << k;
    EXPECT_NEAR(done.returns[k], want_done[k] + values[k], 1e-5) << k;
  }
  EXPECT_GT(cut.advantages[0], done.advantages[0]) << "the horizon's bootstrap of 7 reached the first decision";
  EXPECT_THROW(gae({1.0f}, {}, 0.0f, true, g, l), Exception);
}

// With periods, gamma is per period of time: a decision whose action lasted
// k periods discounts what follows by gamma^k, and decisions that each last
// one period are the per-decision GAE.
TEST(Gae, DiscountsByTheTimeEachActionLasted) {
  const std::vector<float> rewards{1.0f, 0.0f, -0.5f, 2.0f}, values{0.5f, 0.4f, 0.3f, 0.2f};
  const double g = 0.9, l = 0.8;
  const auto per_decision = gae(rewards, values, 7.0f, false, g, l);
  const auto one_each = gae(rewards, values, 7.0f, false, g, l, {1.0f, 1.0f, 1.0f, 1.0f});
  for (std::size_t k = 0; k < rewards.size(); ++k) EXPECT_FLOAT_EQ(one_each.advantages[k], per_decision.advantages[k]);

  // The last action lasted 3 periods: its delta takes gamma^3 of the bootstrap.
  const auto long_last = gae(rewards, values, 7.0f, false, g, l, {1.0f, 1.0f, 1.0f, 3.0f});
  EXPECT_NEAR(long_last.advantages[3], 2.0 + std::pow(g, 3.0) * 7.0 - 0.2, 1e-5);
  // The first lasted a tenth of a period: the second decision's value is
  // discounted by gamma^0.1, its advantage by gamma^0.1 x lambda.
  const auto short_first = gae(rewards, values, 7.0f, false, g, l, {0.1f, 1.0f, 1.0f, 1.0f});
  const double d = std::pow(g, 0.1);
  EXPECT_NEAR(short_first.advantages[0], 1.0 + d * 0.4 - 0.5 + d * l * per_decision.advantages[1], 1e-5);
  EXPECT_THROW(gae(rewards, values, 7.0f, false, g, l, {1.0f}), Exception);
}

TEST(Ppo, AdvantagesAreNormalisedOverTheValidSamplesOnly) {
  const auto a = torch::tensor({1.0f, 2.0f, 3.0f, 100.0f});
  const auto valid = torch::tensor({true, true, true, false});
  const auto n = normalise_advantages(a, valid);
  EXPECT_NEAR(n.slice(0, 0, 3).mean().item<float>(), 0.0f, 1e-5);
  EXPECT_NEAR(n.slice(0, 0, 3).pow(2).mean().item<float>(), 1.0f, 1e-3);
  EXPECT_EQ(n[3].item<float>(), 0.0f);
}

TEST(Ppo, TheLossClipsTheRatioAndTheValue) {
  TrainingConfig c;
  Minibatch b;
  // Sample 0: ratio e^0.5 > 1.2 with a positive advantage: clipped, no gradient.
  // Sample 1: ratio 1 exactly: the plain surrogate.
  b.log_prob = torch::tensor({0.5f, 0.0f}).requires_grad_(true);
  b.old_log_prob = torch::tensor({0.0f, 0.0f});
  b.advantages = torch::tensor({1.0f, -2.0f});
  b.entropy = torch::tensor({1.0f, 3.0f});
  b.value = torch::tensor({1.0f, 0.0f}).requires_grad_(true);
  b.old_value = torch::tensor({0.0f, 0.0f});
  b.returns = torch::tensor({0.0f, 0.0f});
  const PpoLoss loss = ppo_loss(b, c);
  EXPECT_NEAR(loss.policy.item<float>(), -(1.2f * 1.0f + 1.0f * -2.0f) / 2, 1e-6);
  // The value moved by 1 from its old 0; clipped it would be 0.2: the larger error, 1, counts.
  EXPECT_NEAR(loss.value.item<float>(), 0.5f * (1.0f + 0.0f) / 2, 1e-6);
  EXPECT_NEAR(loss.entropy.item<float>(), 2.0f, 1e-6);
  EXPECT_NEAR(loss.clip_fraction, 0.5, 1e-9);
  EXPECT_NEAR(loss.approx_kl, -0.25, 1e-6);
  EXPECT_NEAR(loss.total.item<float>(),
              c.value_coef * loss.value.item<float>() + loss.policy.item<float>() - c.entropy_coef * 2.0f, 1e-6);
  loss.total.backward();
  EXPECT_EQ(b.log_prob.grad()[0].item<float>(), 0.0f) << "a clipped ratio passes no gradient";
  EXPECT_NE(b.log_prob.grad()[1].item<float>(), 0.0f);
}

TEST(Ppo, TheValueMovesAtMostValueClipTowardsAFarReturnUnlessUnclipped) {
  Minibatch b;
  b.log_prob = torch::tensor({0.0f});
  b.old_log_prob = torch::tensor({0.0f});
  b.advantages = torch::tensor({1.0f});
  b.entropy = torch::tensor({1.0f});
  b.old_value = torch::tensor({0.0f});
  b.returns = torch::tensor({-22.0f});  // a return of the paper's reward
  auto value_gradient = [&](double value_clip) {
    TrainingConfig c;
    c.value_clip = value_clip;
    b.value = torch::tensor({-0.5f}).requires_grad_(true);  // already 0.5 on its way
    const PpoLoss loss = ppo_loss(b, c);
    loss.value.backward();
    return std::pair{loss.value.item<float>(), b.value.grad()[0].item<float>()};
  };
  const auto [clipped_loss, clipped_grad] = value_gradient(0.2);
  EXPECT_NEAR(clipped_loss, 0.5f * 21.8f * 21.8f, 1e-3) << "the error of the value held at 0.2 from its old one";
  EXPECT_EQ(clipped_grad, 0.0f) << "past value_clip the value gets no further this update";
  const auto [free_loss, free_grad] = value_gradient(0.0);
  EXPECT_NEAR(free_loss, 0.5f * 21.5f * 21.5f, 1e-3);
  EXPECT_NEAR(free_grad, 21.5f, 1e-3) << "unclipped, it keeps moving towards the return";
}

TEST(Ppo, TheGradientsCosineComparesTheirDirectionsOnly) {
  auto w = torch::zeros({2}, torch::requires_grad());
  auto unused = torch::zeros({3}, torch::requires_grad());  // never given a gradient: zeros
  const auto pull = [&](float x, float y) {
    w.mutable_grad() = torch::tensor({x, y});
    return flat_gradient({w, unused});
  };
  const torch::Tensor east = pull(1, 0);
  ASSERT_EQ(east.numel(), 5);
  EXPECT_NEAR(cosine(east, pull(2, 0)), 1.0, 1e-12);
  EXPECT_NEAR(cosine(east, pull(0, 3)), 0.0, 1e-12);
  EXPECT_NEAR(cosine(east, pull(-1, 0)), -1.0, 1e-12);
  EXPECT_NEAR(cosine(east, pull(1, 1)), std::sqrt(0.5), 1e-12);
  EXPECT_EQ(cosine(east, pull(0, 0)), 0.0) << "a zero gradient agrees with nothing";
  EXPECT_THROW((void)cosine(east, torch::zeros({2}, torch::kFloat64)), Exception);
}

TEST(Ppo, TheHalvesGradientCosineTakesEachHalfsMeanLossInPieces) {
  // Sample i pulls w towards its target: loss (w - t_i)², gradient -2 t_i at w = 0.
  const auto w = torch::zeros({2}, torch::dtype(torch::kFloat64).requires_grad(true));
  const torch::Tensor targets = torch::tensor({1.0, 0.0, 1.0, 0.0, 1.0, 0.0,               // episode 0
                                               0.0, 1.0, 0.0, 1.0,                         // episode 1
                                               0.0, 1.0, 0.0, 1.0, 5.0, 1.0}, torch::kFloat64)  // episode 2
                                    .view({8, 2});
  const auto loss_of = [&](const std::vector<std::int64_t>& part) {
    return (w - targets.index_select(0, torch::tensor(part))).pow(2).sum(1).mean();
  };
  // Episode 0 against episodes 1 and 2: mean targets (1, 0) and (1, 1). In
  // pieces of 2 the second half's are 2, 2 and 1 samples: weighted by their
  // size they make its mean (unweighted they would give 5 / sqrt(34)).
  EXPECT_NEAR(gradient_cosine({3, 2, 3}, 2, loss_of, {w}), std::sqrt(0.5), 1e-12);
  EXPECT_NEAR(gradient_cosine({3, 2, 3}, 100, loss_of, {w}), std::sqrt(0.5), 1e-12);
  EXPECT_EQ(w.grad().abs().sum().item<double>(), 0.0) << "the gradients are left zero";
  EXPECT_EQ(gradient_cosine({8}, 2, loss_of, {w}), 0.0) << "one episode has no halves";
}

TEST(Ppo, MinibatchesPartitionTheSamplesTheSameWayForTheSameSeed) {
  Rng a(5), b(5), c(6);
  const auto x = minibatches(100, 12, a), y = minibatches(100, 12, b), z = minibatches(100, 12, c);
  ASSERT_EQ(x.size(), 12u);
  std::set<std::int64_t> seen;
  for (const auto& m : x) {
    EXPECT_GE(m.size(), 8u);
    EXPECT_LE(m.size(), 9u);
    for (auto i : m) EXPECT_TRUE(seen.insert(i).second) << i << " twice";
  }
  EXPECT_EQ(seen.size(), 100u);
  EXPECT_EQ(x, y);
  EXPECT_NE(x, z);
  Rng d(1);
  EXPECT_EQ(minibatches(5, 12, d).size(), 5u) << "never an empty minibatch";
}

TEST(Ppo, TheLossFallsOnAFixedSyntheticBatch) {
  // A tiny actor-critic over 4 features and 5 actions; the advantages say
  // action (feature argmax) is good, the returns are a linear function.
  torch::manual_seed(3);
  torch::nn::Linear actor(4, 5), critic(4, 1);
  const std::int64_t n = 240;
  const auto features = torch::randn({n, 4});
  const auto actions = torch::randint(0, 5, {n});
  const auto good = (actions == features.argmax(1) % 5).to(torch::kFloat);
  const auto advantages_raw = good * 2.0 - 1.0;
  const auto returns = features.matmul(torch::tensor({0.5f, -1.0f, 0.25f, 2.0f}));
  torch::Tensor old_log_prob, old_value;
  {
    torch::NoGradGuard no_grad;
    old_log_prob = torch::log_softmax(actor->forward(features), 1).gather(1, actions.unsqueeze(1)).squeeze(1);
    old_value = critic->forward(features).squeeze(1);
  }
  const auto advantages = normalise_advantages(advantages_raw, torch::ones({n}, torch::kBool));
  TrainingConfig c;
  torch::optim::Adam actor_opt(actor->parameters(), torch::optim::AdamOptions(c.actor_lr * 20).eps(c.adam_eps));
  torch::optim::Adam critic_opt(critic->parameters(), torch::optim::AdamOptions(c.critic_lr * 400).eps(c.adam_eps));
  auto evaluate = [&](const torch::Tensor& idx) {
    Minibatch b;
    const auto logits = actor->forward(features.index_select(0, idx));
    const auto logp = torch::log_softmax(logits, 1);
    b.log_prob = logp.gather(1, actions.index_select(0, idx).unsqueeze(1)).squeeze(1);
    b.entropy = -(logp.exp() * logp).sum(1);
    b.old_log_prob = old_log_prob.index_select(0, idx);
    b.value = critic->forward(features.index_select(0, idx)).squeeze(1);
    b.old_value = old_value.index_select(0, idx);
    b.returns = returns.index_select(0, idx);
    b.advantages = advantages.index_select(0, idx);
    return ppo_loss(b, c);
  };
  const auto all = torch::arange(n);
  const double before_policy = evaluate(all).policy.item<double>(), before_value = evaluate(all).value.item<double>();
  Rng rng(1);
  for (int epoch = 0; epoch < c.epochs; ++epoch)
    for (const auto& m : minibatches(n, c.minibatches, rng)) {
      const PpoLoss loss = evaluate(torch::tensor(m));
      actor_opt.zero_grad(), critic_opt.zero_grad();
      loss.total.backward();
      torch::nn::utils::clip_grad_norm_(actor->parameters(), c.max_grad_norm);
      torch::nn::utils::clip_grad_norm_(critic->parameters(), c.max_grad_norm);
      actor_opt.step(), critic_opt.step();
    }
  const PpoLoss after = evaluate(all);
  EXPECT_LT(after.policy.item<double>(), before_policy - 0.05) << "the surrogate did not improve";
  EXPECT_LT(after.value.item<double>(), before_value) << "the critic did not get closer to the returns";
}

TEST(Imitation, TheTeachersActionsBecomeTheLikelyOnesOnAFixedBatch) {
  // A tiny actor-critic over 4 features and 5 actions; the teacher takes the
  // feature argmax, the returns are a linear function.
  torch::manual_seed(4);
  torch::nn::Linear actor(4, 5), critic(4, 1);
  const std::int64_t n = 240;
  const auto features = torch::randn({n, 4});
  const auto teacher = features.argmax(1);
  const auto returns = features.matmul(torch::tensor({0.5f, -1.0f, 0.25f, 2.0f}));
  torch::Tensor old_value;
  {
    torch::NoGradGuard no_grad;
    old_value = critic->forward(features).squeeze(1);
  }
  TrainingConfig c;
  torch::optim::Adam actor_opt(actor->parameters(), torch::optim::AdamOptions(c.actor_lr * 20).eps(c.adam_eps));
  torch::optim::Adam critic_opt(critic->parameters(), torch::optim::AdamOptions(c.critic_lr * 400).eps(c.adam_eps));
  auto evaluate = [&](const torch::Tensor& idx) {
    Minibatch b;
    const auto logp = torch::log_softmax(actor->forward(features.index_select(0, idx)), 1);
    b.log_prob = logp.gather(1, teacher.index_select(0, idx).unsqueeze(1)).squeeze(1);
    b.entropy = -(logp.exp() * logp).sum(1);
    b.value = critic->forward(features.index_select(0, idx)).squeeze(1);
    b.old_value = old_value.index_select(0, idx);
    b.returns = returns.index_select(0, idx);
    return imitation_loss(b, c);
  };
  auto agreement = [&] {
    torch::NoGradGuard no_grad;
    return (actor->forward(features).argmax(1) == teacher).to(torch::kFloat).mean().item<double>();
  };
  const auto all = torch::arange(n);
  const PpoLoss before = evaluate(all);
  EXPECT_EQ(before.approx_kl, 0.0);
  EXPECT_EQ(before.clip_fraction, 0.0);
  const double agreed_before = agreement();
  Rng rng(1);
  for (int epoch = 0; epoch < 20; ++epoch)
    for (const auto& m : minibatches(n, c.minibatches, rng)) {
      const PpoLoss loss = evaluate(torch::tensor(m));
      actor_opt.zero_grad(), critic_opt.zero_grad();
      loss.total.backward();
      actor_opt.step(), critic_opt.step();
    }
  const PpoLoss after = evaluate(all);
  EXPECT_LT(after.policy.item<double>(), 0.5 * before.policy.item<double>()) << "the teacher's actions' NLL";
  EXPECT_GT(agreement(), 0.9) << "from " << agreed_before;
  EXPECT_LT(after.value.item<double>(), before.value.item<double>());
}

}  // namespace
}  // namespace comap::training
