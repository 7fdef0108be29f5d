// The actor, Sinkhorn, the critics and the policy head (NEURAL.md "Network").
#include <torch/nn/module.h>
#include <torch/utils.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <numeric>
#include <string>

#include "comap/core/result.hpp"
#include "comap/core/rng.hpp"
#include "comap/neural/policy.hpp"
#include "neural_fixture.hpp"

namespace comap::neural::test {
namespace {

Graph permuted(const Graph& g, const std::vector<int>& robot_order, const std::vector<int>& frontier_order) {
  Graph p = g;
  const int R = g.robot_count(), F = g.frontier_count();
  for (int i = 0; i < R; ++i) p.robots[i] = g.robots[robot_order[i]];
  for (int j = 0; j < F; ++j) p.frontiers[j] = g.frontiers[frontier_order[j]];
  for (int i = 0; i < R; ++i)
    for (int j = 0; j < F; ++j) {
      p.distance[i * F + j] = g.distance[robot_order[i] * F + frontier_order[j]];
      p.outside_window[i * F + j] = g.outside_window[robot_order[i] * F + frontier_order[j]];
    }
  return p;
}

std::vector<int> shuffled(int n, Rng& rng) {
  std::vector<int> order(n);
  std::iota(order.begin(), order.end(), 0);
  for (int i = n - 1; i > 0; --i) std::swap(order[i], order[rng.uniform_int(0, i)]);
  return order;
}

TEST_F(NeuralTest, ParameterCountFollowsTheArchitecture) {
  // Linear(i, o) holds i * o + o. Encoder 4-32-64-128-256-32, edge 1-32-32,
  // self layer: 4 32x32 projections + update 64-64-32, cross layer: logit
  // 96-32-1 + update, 6 history-robot and 6 history-goal self layers, bin score.
  auto lin = [](int64_t i, int64_t o) { return i * o + o; };
  const int64_t encoder = lin(4, 32) + lin(32, 64) + lin(64, 128) + lin(128, 256) + lin(256, 32);
  const int64_t edge = lin(1, 32) + lin(32, 32);
  const int64_t update = lin(64, 64) + lin(64, 32);
  const int64_t self_layer = 4 * lin(32, 32) + update, cross_layer = lin(96, 32) + lin(32, 1) + update;
  const int64_t expected = encoder + edge + 3 * self_layer + 3 * cross_layer + 12 * self_layer + 1;
  EXPECT_EQ(parameter_count(*Actor()), expected);
  EXPECT_EQ(expected, 238052);  // the authors' 240165 less their unused ablation score_layer (2113)
  EXPECT_EQ(parameter_count(*Actor(ActorConfig{.use_history = false})), expected - 12 * self_layer);
  EXPECT_EQ(parameter_count(*Actor(ActorConfig{.affinity = Affinity::kNodeCorrelation})), expected + lin(64, 32) + lin(32, 1));
  EXPECT_EQ(parameter_count(*Actor(ActorConfig{.affinity = Affinity::kGeodesicResidual})), expected + 1);  // the gate
}

TEST_F(NeuralTest, ReorderingRobotsOrFrontiersPermutesTheOutput) {
  Actor actor = double_actor(1);
  Rng rng(3);
  for (int trial = 0; trial < 3; ++trial) {
    const Graph g = random_graph({.robots = 3 + trial, .frontiers = 17, .history_robots = 4, .history_goals = 5}, 10 + trial);
    const auto robot_order = shuffled(g.robot_count(), rng), frontier_order = shuffled(g.frontier_count(), rng);
    Graph with_history_shuffled = permuted(g, robot_order, frontier_order);
    std::reverse(with_history_shuffled.history_robots.begin(), with_history_shuffled.history_robots.end());
    std::reverse(with_history_shuffled.history_goals.begin(), with_history_shuffled.history_goals.end());
    const auto a = run(actor, {g}), b = run(actor, {with_history_shuffled});
    for (int i = 0; i < g.robot_count(); ++i)
      for (int j = 0; j < g.frontier_count(); ++j) {
        EXPECT_NEAR(b.logits[0][i][j].item<double>(), a.logits[0][robot_order[i]][frontier_order[j]].item<double>(), 1e-9)
            << "trial " << trial << " robot " << i << " frontier " << j;
        EXPECT_NEAR(b.affinity[0][i][j].item<double>(), a.affinity[0][robot_order[i]][frontier_order[j]].item<double>(),
                    1e-9);
      }
    // The output varies over frontiers, so the comparison above means something.
    EXPECT_GT((a.logits[0][0] - a.logits[0][0].mean()).abs().max().item<double>(), 1e-3);
  }
}

TEST_F(NeuralTest, SinkhornColumnsMeetTheirMarginalsAndRowsConverge) {
  // Two graphs, the second padded: R = 3, F = 5 and R = 2, F = 4.
  const auto robot_mask = torch::tensor({1, 1, 1, 1, 1, 0}, torch::kBool).view({2, 3});
  const auto frontier_mask = torch::tensor({1, 1, 1, 1, 1, 1, 1, 1, 1, 0}, torch::kBool).view({2, 5});
  const auto scores = torch::randn({2, 3, 5}, torch::kFloat64) * 3;
  const auto bin = torch::tensor(1.0, torch::kFloat64);
  const int64_t Rs[2] = {3, 2}, Fs[2] = {5, 4};
  for (int iterations : {5, 300}) {
    const auto z = log_optimal_transport(scores, bin, robot_mask, frontier_mask, iterations);
    ASSERT_EQ(z.sizes(), (std::vector<int64_t>{2, 4, 6}));
    for (int b = 0; b < 2; ++b) {
      const int64_t R = Rs[b], F = Fs[b];
      const double n = static_cast<double>(R + F);
      // Take the real rows and columns plus the dustbins (index 3 and 5).
      std::vector<int64_t> rows(R), cols(F);
      std::iota(rows.begin(), rows.end(), 0);
      std::iota(cols.begin(), cols.end(), 0);
      rows.push_back(3), cols.push_back(5);
      const auto p = (z[b].index_select(0, torch::tensor(rows)).index_select(1, torch::tensor(cols)) - std::log(n)).exp();
      const auto col_sums = p.sum(0), row_sums = p.sum(1);
      for (int64_t j = 0; j < F; ++j) EXPECT_NEAR(col_sums[j].item<double>(), 1 / n, 1e-12) << "graph " << b;
      EXPECT_NEAR(col_sums[F].item<double>(), R / n, 1e-12);
      const double row_tol = iterations == 5 ? 0.2 / n : 1e-9;
      for (int64_t i = 0; i < R; ++i) EXPECT_NEAR(row_sums[i].item<double>(), 1 / n, row_tol) << "graph " << b;
      EXPECT_NEAR(row_sums[R].item<double>(), F / n, iterations == 5 ? 0.2 * F / n : 1e-9);
      // Padded entries hold no mass.
      EXPECT_NEAR((z[b] - std::log(n)).exp().sum().item<double>(), 1.0, iterations == 5 ? 0.2 : 1e-9);
    }
  }
}

/// Checks one entry of every live weight and bias of `actor` against central
/// finite differences on a tiny graph; `dead` names the parameters that must
/// get no gradient. Returns the number of entries checked.
int expect_gradients_match_finite_differences(Actor& actor, const std::function<bool(const std::string&)>& dead) {
  Graph g;
  g.robots = {{10, 10}, {30, 40}};
  g.frontiers = {{12, 50}, {80, 20}, {60, 60}, {10, 10}, {30, 40}};
  g.history_robots = {{20, 20}};
  g.history_goals = {{70, 70}, {5, 90}};
  g.distance = {0.5F, 1.5F, 2.5F, 0.0F, 0.8F, 1.1F, 0.3F, 1.9F, 0.8F, 0.0F};
  g.outside_window = {0, 1, 0, 0, 0, 0, 0, 0, 0, 0};
  const GraphBatch batch = make_batch({g}).to(torch::kFloat64);
  const auto weights = torch::randn({1, 2, 5}, torch::kFloat64);
  const auto actions = torch::tensor({2, 1}, torch::kInt64).view({1, 2});
  auto loss_of = [&] {
    const auto out = actor->forward(batch);
    return (out.logits * weights).sum() * 0.01 + log_prob(out.logits, actions, batch.robot_mask).sum() +
           0.5 * entropy(out.logits, batch.robot_mask).sum();
  };
  actor->zero_grad();
  loss_of().backward();
  Rng rng(11);
  int checked = 0;
  for (auto& p : actor->named_parameters()) {
    if (dead(p.key())) {
      EXPECT_FALSE(p.value().grad().defined()) << p.key();
      continue;
    }
    EXPECT_TRUE(p.value().grad().defined()) << p.key() << " gets no gradient";
    if (!p.value().grad().defined()) continue;
    auto flat = p.value().detach().view({-1});
    const auto grad = p.value().grad().view({-1});
    const int64_t i = rng.uniform_int(0, flat.numel() - 1);
    const double eps = 1e-6, original = flat[i].item<double>();
    double up = 0, down = 0;
    {
      torch::NoGradGuard no_grad;
      flat[i] = original + eps;
      up = loss_of().item<double>();
      flat[i] = original - eps;
      down = loss_of().item<double>();
      flat[i] = original;
    }
    const double numeric = (up - down) / (2 * eps), analytic = grad[i].item<double>();
    EXPECT_NEAR(analytic, numeric, 1e-5 * std::max(1.0, std::abs(numeric))) << p.key() << "[" << i << "]";
    ++checked;
  }
  EXPECT_NE(actor->named_parameters()["bin_score"].grad().item<double>(), 0.0);
  return checked;
}

TEST_F(NeuralTest, GradientsMatchFiniteDifferencesOnATinyGraph) {
  Actor actor = double_actor(5);
  // The authors' dead parameters: the last layer's update and the history
  // layers 4 and 5 reach no output.
  auto dead = [](const std::string& name) {
    for (const char* prefix : {"layer5.update.", "history_robot4.", "history_robot5.", "history_goal4.", "history_goal5."})
      if (name.rfind(prefix, 0) == 0) return true;
    return false;
  };
  EXPECT_GT(expect_gradients_match_finite_differences(actor, dead), 100);  // one entry of every live weight and bias
}

TEST_F(NeuralTest, TheNodeCorrelationAblationRunsEveryLayerAndLearnsItsScoreLayer) {
  Actor actor = double_actor(5, ActorConfig{.affinity = Affinity::kNodeCorrelation});
  // Its affinity reads the descriptors leaving the last layer: nothing is dead.
  EXPECT_GT(expect_gradients_match_finite_differences(actor, [](const std::string&) { return false; }), 130);
  EXPECT_TRUE(actor->named_parameters()["score_hidden.weight"].grad().defined());
}

TEST_F(NeuralTest, TheGeodesicAblationIsTwoOverTheDistanceThroughSinkhornWithOnlyItsDustbinLearned) {
  Actor actor = double_actor(5, ActorConfig{.affinity = Affinity::kGeodesic});
  EXPECT_EQ(parameter_count(*actor), 1);
  EXPECT_EQ(expect_gradients_match_finite_differences(actor, [](const std::string&) { return false; }), 1);
  const Graph g = random_graph({.robots = 3, .frontiers = 12, .history_robots = 2, .history_goals = 2}, 4);
  const auto out = run(actor, {g});
  for (int r = 0; r < g.robot_count(); ++r)
    for (int f = 0; f < g.frontier_count(); ++f) {
      const double d = std::min(g.distance[static_cast<std::size_t>(r * g.frontier_count() + f)], kDistanceCap);
      EXPECT_NEAR(out.affinity[0][r][f].item<double>(), 2 / (d + 1e-3), 1e-5 * (2 / (d + 1e-3)));
    }
  // Only the distances matter: other node positions give the same logits.
  Graph moved = g;
  for (auto& c : moved.robots) c = {c.row + 3, c.col + 1};
  for (auto& c : moved.frontiers) c = {c.row + 1, c.col + 2};
  moved.history_robots.clear();
  EXPECT_TRUE(torch::equal(run(actor, {moved}).logits, out.logits));
}

// The geodesic residual starts as its prior exactly, 0.2 / (d + 0.5) (its
// gate is 0), and its gradient reaches the gate and, once the gate is open,
// every live weight of the method's network.
TEST_F(NeuralTest, TheGeodesicResidualStartsAsItsGeodesicPriorAndLearnsACorrectionToIt) {
  Actor residual = double_actor(5, ActorConfig{.affinity = Affinity::kGeodesicResidual});
  const Graph g = random_graph({.robots = 3, .frontiers = 12, .history_robots = 2, .history_goals = 2}, 4);
  const auto before = run(residual, {g});
  for (int r = 0; r < g.robot_count(); ++r)
    for (int f = 0; f < g.frontier_count(); ++f) {
      const double d = std::min(g.distance[static_cast<std::size_t>(r * g.frontier_count() + f)], kDistanceCap);
      EXPECT_NEAR(before.affinity[0][r][f].item<double>(), 0.2 / (d + 0.5), 1e-12);
    }
  {
    torch::NoGradGuard no_grad;
    residual->named_parameters()["residual_gate"].fill_(0.3);
  }
  EXPECT_FALSE(torch::allclose(run(residual, {g}).logits, before.logits));
  auto dead = [](const std::string& name) {
    for (const char* prefix : {"layer5.update.", "history_robot4.", "history_robot5.", "history_goal4.", "history_goal5."})
      if (name.rfind(prefix, 0) == 0) return true;
    return false;
  };
  EXPECT_GT(expect_gradients_match_finite_differences(residual, dead), 100);
  EXPECT_NE(residual->named_parameters()["residual_gate"].grad().item<double>(), 0.0);
}

TEST_F(NeuralTest, EveryArchitectureNameIsReadBackAsItsConfigAndAnUnknownOneIsNamed) {
  for (bool history : {true, false})
    for (Affinity affinity :
         {Affinity::kLearned, Affinity::kGeodesic, Affinity::kNodeCorrelation, Affinity::kGeodesicResidual})
      for (int iterations : {1, 5, 12}) {
        const ActorConfig c{.use_history = history, .sinkhorn_iterations = iterations, .affinity = affinity};
        const ActorConfig back = ActorConfig::from_architecture(c.architecture(), "model");
        EXPECT_EQ(back.use_history, history) << c.architecture();
        EXPECT_EQ(back.sinkhorn_iterations, iterations) << c.architecture();
        EXPECT_EQ(back.affinity, affinity) << c.architecture();
      }
  // The shipped model's name is the one it always had.
  EXPECT_EQ(ActorConfig{}.architecture(), "neuralcomapping-mgnn d32 sscscs h4 history sinkhorn5");
  for (const char* bad : {"", "neuralcomapping-mgnn d32 sscscs h4 history sinkhorn0",
                          "neuralcomapping-mgnn d32 sscscs h4 history sinkhorn5 affinity-learned",
                          "neuralcomapping-mgnn d32 sscscs h4 history sinkhorn5 affinity-cosine", "ans-cen"}) {
    try {
      (void)ActorConfig::from_architecture(bad, "model file 'm.pt'");
      ADD_FAILURE() << "accepted '" << bad << "'";
    } catch (const Exception& e) {
      EXPECT_EQ(e.code(), ErrorCode::kInvalidArgument);
      EXPECT_NE(std::string(e.what()).find("model file 'm.pt' holds architecture '" + std::string(bad) + "'"),
                std::string::npos)
          << e.what();
    }
  }
  EXPECT_THROW((void)affinity_from("cosine", "training.actor_affinity"), Exception);
}

TEST_F(NeuralTest, BatchedForwardWithPaddingEqualsThePerGraphForwards) {
  Actor actor = double_actor(2);
  const std::vector<Graph> graphs = {
      random_graph({.robots = 1, .frontiers = 4, .history_robots = 0, .history_goals = 2}, 1),
      random_graph({.robots = 5, .frontiers = 30, .history_robots = 3, .history_goals = 0}, 2),
      random_graph({.robots = 3, .frontiers = 12, .history_robots = 7, .history_goals = 5}, 3),
      random_graph({.robots = 2, .frontiers = 6, .history_robots = 0, .history_goals = 0}, 4),
  };
  const auto batched = run(actor, graphs);
  const int64_t R = batched.logits.size(1), F = batched.logits.size(2);
  for (std::size_t b = 0; b < graphs.size(); ++b) {
    const auto alone = run(actor, {graphs[b]});
    const int64_t r = graphs[b].robot_count(), f = graphs[b].frontier_count();
    const auto part = [&](const torch::Tensor& t) { return t[static_cast<int64_t>(b)].narrow(0, 0, r).narrow(1, 0, f); };
    EXPECT_TRUE(torch::allclose(part(batched.logits), alone.logits[0], 1e-9, 1e-8)) << "graph " << b;
    EXPECT_TRUE(torch::allclose(part(batched.affinity), alone.affinity[0], 1e-9, 1e-9)) << "graph " << b;
    // The dustbin row and column sit after the padding (index R and F).
    EXPECT_TRUE(torch::allclose(batched.transport[static_cast<int64_t>(b)][R].narrow(0, 0, f),
                                alone.transport[0][r].narrow(0, 0, f), 1e-9, 1e-9))
        << "graph " << b << " dustbin row";
    EXPECT_TRUE(torch::allclose(batched.transport[static_cast<int64_t>(b)].narrow(0, 0, r).select(1, F),
                                alone.transport[0].narrow(0, 0, r).select(1, f), 1e-9, 1e-9))
        << "graph " << b << " dustbin column";
    // Padding is masked with a finite score, never chosen.
    if (f < F) {
      EXPECT_EQ(batched.logits[static_cast<int64_t>(b)][0][F - 1].item<double>(), kMaskedScore);
    }
  }
  EXPECT_TRUE(torch::isfinite(batched.logits).all().item<bool>());
}

TEST_F(NeuralTest, MasksPushUnreachableAndOutsideWindowPairsBelowEveryOther) {
  Actor actor = double_actor(4);
  const Graph g = random_graph({.robots = 4, .frontiers = 40, .unreachable_share = 0.3, .outside_share = 0.2}, 9);
  const auto out = run(actor, {g});
  for (int r = 0; r < g.robot_count(); ++r) {
    double worst_free = 1e300, best_unreachable = -1e300, best_outside = -1e300;
    for (int f = 0; f < g.frontier_count(); ++f) {
      const double s = out.logits[0][r][f].item<double>();
      if (outside_window(g, r, f)) best_outside = std::max(best_outside, s);
      else if (unreachable(g, r, f)) best_unreachable = std::max(best_unreachable, s);
      else worst_free = std::min(worst_free, s);
    }
    EXPECT_LT(best_unreachable, worst_free - 15 * 20 + 1e-9) << "robot " << r;
    EXPECT_LT(best_outside, worst_free - 15 * 40 + 1e-9) << "robot " << r;
  }
}

TEST_F(NeuralTest, OneRobotGetsAFlatSinkhornInputAsTheAuthorsNote) {
  Actor actor = double_actor(6);
  const auto a = run(actor, {random_graph({.robots = 1, .frontiers = 9, .unreachable_share = 0, .outside_share = 0}, 1)});
  // log-softmax over a one-robot axis is 0 everywhere: all frontiers tie.
  EXPECT_LT((a.logits[0][0] - a.logits[0][0][0]).abs().max().item<double>(), 1e-9);
}

TEST_F(NeuralTest, AMaskedFrontierIsNeverChosenDeterministicallyWhenAnAllowedOneExists) {
  for (std::uint64_t seed = 0; seed < 20; ++seed) {
    torch::manual_seed(seed);
    Actor actor;
    const Graph g = random_graph({.robots = 3, .frontiers = 25, .unreachable_share = 0.6, .outside_share = 0.3}, seed);
    const GraphBatch batch = make_batch({g});
    torch::NoGradGuard no_grad;
    const auto choice = choose_deterministic(actor->forward(batch).logits, batch)[0];
    ASSERT_EQ(choice.size(), 3u);
    for (int r = 0; r < 3; ++r)
      EXPECT_TRUE(!unreachable(g, r, choice[r]) && !outside_window(g, r, choice[r])) << "seed " << seed << " robot " << r;
    // F >= R allowed frontiers (each robot's own cell at least): distinct.
    EXPECT_NE(choice[0], choice[1]);
    EXPECT_NE(choice[0], choice[2]);
    EXPECT_NE(choice[1], choice[2]);
  }
}

TEST_F(NeuralTest, TheAssignmentOverridesLogitsThatPreferAMaskedFrontier) {
  // Hand-made logits: frontier 0 is the best of both rows but unreachable for
  // robot 0 and outside robot 1's window; frontier 2 is both robots' second choice.
  Graph g;
  g.robots = {{1, 1}, {2, 2}};
  g.frontiers = {{5, 5}, {6, 6}, {7, 7}, {8, 8}};
  g.distance = {3.0F, 1.0F, 1.0F, 1.0F, 1.0F, 1.0F, 1.0F, 1.0F};
  g.outside_window = {0, 0, 0, 0, 1, 0, 0, 0};
  const GraphBatch batch = make_batch({g});
  const auto logits = torch::tensor({10.0, 1.0, 5.0, 0.0, 10.0, 0.0, 6.0, 4.0}).view({1, 2, 4});
  const auto choice = choose_deterministic(logits, batch)[0];
  // Best distinct allowed pairs: robot 0 -> 2 and robot 1 -> 3 (5 + 4) beat 0 -> 1, 1 -> 2 (1 + 6).
  EXPECT_EQ(choice, (std::vector<int>{2, 3}));
  // Fewer allowed frontiers than robots: the one left out shares its best allowed one.
  Graph narrow = g;
  narrow.distance = {3.0F, 3.0F, 1.0F, 3.0F, 3.0F, 3.0F, 1.0F, 3.0F};
  narrow.outside_window.clear();
  const auto shared = choose_deterministic(logits, make_batch({narrow}))[0];
  EXPECT_EQ(shared, (std::vector<int>{2, 2}));
}

TEST_F(NeuralTest, SamplingIsSeededNeverPicksPaddingAndLogProbMatches) {
  Actor actor;
  const std::vector<Graph> graphs = {random_graph({.robots = 2, .frontiers = 3}, 1),
                                     random_graph({.robots = 4, .frontiers = 20}, 2)};
  const GraphBatch batch = make_batch(graphs);
  const auto out = actor->forward(batch);
  auto gen_a = make_generator(42), gen_b = make_generator(42);
  const auto a = sample(out.logits, batch.robot_mask, gen_a), b = sample(out.logits, batch.robot_mask, gen_b);
  EXPECT_TRUE(torch::equal(a, b));
  for (int k = 0; k < 50; ++k) {
    const auto s = sample(out.logits, batch.robot_mask, gen_a);
    for (int r = 0; r < 2; ++r) EXPECT_LT(s[0][r].item<int64_t>(), graphs[0].frontier_count());
    EXPECT_EQ(s[0][2].item<int64_t>(), 0);  // padded robot
  }
  // log_prob sums the real robots' log-softmax entries.
  const auto lp = log_prob(out.logits, a, batch.robot_mask);
  double expected = 0;
  for (int r = 0; r < 4; ++r) expected += out.logits[1][r].log_softmax(0)[a[1][r].item<int64_t>()].item<double>();
  EXPECT_NEAR(lp[1].item<double>(), expected, 1e-4);
  const auto h = entropy(out.logits, batch.robot_mask);
  EXPECT_TRUE(torch::isfinite(h).all().item<bool>());
  EXPECT_GT(h[1].item<double>(), 0.0);
  h.sum().backward();
  for (const auto& p : actor->parameters())
    if (p.grad().defined()) {
      EXPECT_TRUE(torch::isfinite(p.grad()).all().item<bool>());
    }
}

TEST_F(NeuralTest, WithoutRobotCellsNoDrawIsARobotCellUnlessARobotHasNothingElse) {
  // Two graphs in one batch: in the first, robot cells (both robots' own, and
  // each other's) are the best of both rows; in the second, every frontier
  // node is a robot cell.
  Graph g;
  g.robots = {{10, 10}, {20, 20}};
  g.frontiers = {{10, 10}, {20, 20}, {30, 30}, {40, 40}};
  g.distance.assign(8, 0.5F);
  Graph only_robots;
  only_robots.robots = {{5, 5}, {6, 6}};
  only_robots.frontiers = {{5, 5}, {6, 6}};
  only_robots.distance.assign(4, 0.5F);
  const GraphBatch batch = make_batch({g, only_robots});
  const auto logits = torch::tensor({10.0F, 10.0F, 0.0F, 0.0F, 10.0F, 10.0F, 0.0F, 0.0F,  //
                                     1.0F, 2.0F, 0.0F, 0.0F, 2.0F, 1.0F, 0.0F, 0.0F})
                          .view({2, 2, 4})
                          .masked_fill(~batch.pair_mask(), kMaskedScore);
  const auto masked = without_robot_cells(logits, batch);
  for (int r = 0; r < 2; ++r) {
    for (int f = 0; f < 2; ++f) EXPECT_EQ(masked[0][r][f].item<double>(), kMaskedScore) << "robot " << r << " node " << f;
    for (int f = 2; f < 4; ++f) EXPECT_EQ(masked[0][r][f].item<float>(), 0.0F);
  }
  EXPECT_TRUE(torch::equal(masked[1], logits[1]));  // nothing else to go to: the row stays
  auto gen = make_generator(7);
  for (int k = 0; k < 100; ++k) {
    const auto s = sample(masked, batch.robot_mask, gen);
    for (int r = 0; r < 2; ++r) EXPECT_GE(s[0][r].item<int64_t>(), 2) << "draw " << k << " robot " << r;
  }
  const auto drawn = sample(masked, batch.robot_mask, gen);
  EXPECT_TRUE(torch::isfinite(log_prob(masked, drawn, batch.robot_mask)).all().item<bool>());
  EXPECT_NEAR(entropy(masked, batch.robot_mask)[0].item<double>(), 2 * std::log(2.0), 1e-5);  // two equal nodes a robot
}

TEST_F(NeuralTest, ASamplingTemperatureBelowOneSharpensTheDrawsAndKeepsTheirOrderAndMasks) {
  const Graph g = random_graph({.robots = 3, .frontiers = 9}, 5);
  const GraphBatch batch = make_batch({g});
  torch::NoGradGuard no_grad;
  const auto logits = Actor(ActorConfig{})->forward(batch).logits;
  const auto same = sampling_logits(logits, batch, true, 1.0);
  EXPECT_TRUE(torch::equal(same, logits));
  const auto sharp = sampling_logits(logits, batch, true, 0.5);
  EXPECT_LT(entropy(sharp, batch.robot_mask)[0].item<double>(), entropy(logits, batch.robot_mask)[0].item<double>());
  EXPECT_TRUE(torch::equal(sharp.argmax(2), logits.argmax(2)));
  const auto cells = without_robot_cells(logits, batch) / 0.5;
  EXPECT_TRUE(torch::allclose(sampling_logits(logits, batch, false, 0.5), cells));
  EXPECT_THROW((void)sampling_logits(logits, batch, true, 0.0), Exception);
  EXPECT_THROW((void)sampling_logits(logits, batch, true, std::nan("")), Exception);
}

TEST_F(NeuralTest, BadGraphsAreNamedInTheError) {
  Graph g = random_graph({.robots = 2, .frontiers = 5}, 1);
  Graph bad = g;
  bad.distance.pop_back();
  try {
    (void)make_batch({g, bad});
    FAIL() << "no exception";
  } catch (const Exception& e) {
    EXPECT_EQ(e.code(), ErrorCode::kInvalidArgument);
    EXPECT_NE(std::string(e.what()).find("graph 1: distance has 13 values, expected R x F = 2 x 7"), std::string::npos)
        << e.what();
  }
  bad = g;
  bad.frontiers[3] = {kMaxPooledSide, 4};
  EXPECT_THROW((void)make_batch({bad}), Exception);
  bad.frontiers[3] = {4, -1};
  EXPECT_THROW((void)make_batch({bad}), Exception);
  bad = g;
  bad.distance[0] = std::nanf("");
  EXPECT_THROW((void)make_batch({bad}), Exception);
  bad = g;
  bad.robots.clear();
  EXPECT_THROW((void)make_batch({bad}), Exception);
}

TEST_F(NeuralTest, CriticsMapPooledChannelsToOneValuePerGraph) {
  for (CriticKind kind : {CriticKind::kAuthors, CriticKind::kLight}) {
    Critic critic(kind);
    const auto v = critic->forward(torch::rand({3, kCriticChannels, kPooledSize, kPooledSize}));
    EXPECT_EQ(v.sizes(), (std::vector<int64_t>{3})) << to_string(kind);
    EXPECT_TRUE(torch::isfinite(v).all().item<bool>());
    EXPECT_THROW((void)critic->forward(torch::rand({1, 5, kPooledSize, kPooledSize})), Exception);
  }
  EXPECT_EQ(parameter_count(*Critic(CriticKind::kAuthors)), 3014545);  // ~3 M, as NEURAL.md says
}

}  // namespace
}  // namespace comap::neural::test
