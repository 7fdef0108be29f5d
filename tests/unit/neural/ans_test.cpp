// The ANS baseline's pieces: its input cut from a partly explored map (the
// window, the whole map, the robots, the heading), its Gaussian, where a goal
// lands, the model file and the planners "ans-cen" and "ans-decen".
#include "comap/neural/ans.hpp"

#include <gtest/gtest.h>
#include <torch/torch.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>

#include "../planning/planning_fixture.hpp"
#include "comap/core/result.hpp"
#include "comap/episode/episode.hpp"
#include "comap/neural/policy.hpp"
#include "comap/neural/register.hpp"
#include "comap/sim/scene_source.hpp"

namespace comap::neural {
namespace {

namespace fs = std::filesystem;

class AnsTest : public ::testing::Test {
 protected:
  void SetUp() override {
    torch::set_num_threads(1);
    dir_ = fs::temp_directory_path() / ("comap_ans_test_" + std::to_string(::getpid()) + "_" +
                                        ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::create_directories(dir_);
    torch::manual_seed(11);
    model_ = dir_ / "ans.pt";
    save_ans_network(AnsNetwork(), model_);
  }
  void TearDown() override { fs::remove_all(dir_); }

  static planning::PlanningInput input(std::uint64_t spawn_seed, int robots = 3) {
    const auto f = planning::testing::make_fixture("gibson-middle", 1, robots, 6.0, spawn_seed);
    auto in = planning::prepare_planning_input(f.map, f.robots);
    in.seed = spawn_seed;
    return in;
  }
  Config config(bool sample = false) const {
    Config c;
    c.planning.ans_model = model_.string();
    c.planning.neural_sample = sample;
    return c;
  }

  fs::path dir_, model_;
};

TEST_F(AnsTest, ARobotsInputShowsItsWindowTheWholeMapAndTheOthers) {
  planning::PlanningInput in = input(4);
  const GridGeometry& g = in.static_map.geometry();
  // An obstacle 3 m east of robot 0, in a cell the map had not seen.
  const Point2 p0 = in.robots[0].pose.translation();
  const comap::Cell wall = g.world_to_cell({p0.x + 3.0, p0.y});
  ASSERT_TRUE(g.contains(wall));
  in.static_map.set(wall, CellState::kOccupied);
  in.robots[0].pose = Pose2(p0.x, p0.y, M_PI / 2);  // facing +y: bin (90 + 180) / 5 = 54

  const AnsObservation ob = ans_observation(in);
  ASSERT_EQ(ob.maps.sizes(), (std::vector<int64_t>{3, kAnsChannels, kAnsSide, kAnsSide}));
  EXPECT_EQ(ob.maps.scalar_type(), torch::kUInt8);
  EXPECT_LE(ob.maps.max().item<int>(), 1);
  EXPECT_EQ(ob.headings[0].item<int64_t>(), 54);

  // The window is centred on the robot: 30 window cells (60 map cells, 2 per
  // window cell) east of the centre row and column 60 lies the wall.
  const comap::Cell centre = g.world_to_cell(p0);
  EXPECT_EQ(ob.windows[0].x, centre.x - kAnsWindowCells / 2);
  const int64_t wr = (wall.y - ob.windows[0].y) / 2, wc = (wall.x - ob.windows[0].x) / 2;
  EXPECT_EQ(ob.maps[0][0][wr][wc].item<int>(), 1) << "the dilated obstacle in its window";
  EXPECT_EQ(ob.maps[0][1][wr][wc].item<int>(), 1) << "the wall's cell is explored now";
  EXPECT_EQ(ob.maps[0][1][60][60].item<int>(), 1) << "where it stands is explored";

  // Its own position on the whole map (pooled by 4), and the others: never itself.
  EXPECT_EQ(ob.maps[0][4][centre.y / 4][centre.x / 4].item<int>(), 1);
  EXPECT_EQ(ob.maps[0][7][centre.y / 4][centre.x / 4].item<int>(), 0);
  const comap::Cell other = g.world_to_cell(in.robots[1].pose.translation());
  EXPECT_EQ(ob.maps[0][7][other.y / 4][other.x / 4].item<int>(), 1);
  EXPECT_EQ(ob.maps[1][4][other.y / 4][other.x / 4].item<int>(), 1);
  EXPECT_EQ(ob.maps[1][7][other.y / 4][other.x / 4].item<int>(), 0);
  // The whole-map channels are the same for every robot.
  EXPECT_TRUE(torch::equal(ob.maps[0][5], ob.maps[2][5]));
  EXPECT_TRUE(torch::equal(ob.maps[0][8], ob.maps[1][8]));
}

TEST_F(AnsTest, TheTrajectoryIsDrawnFromThePositionsAtEarlierCycles) {
  planning::PlanningInput in = input(4);
  const Point2 p0 = in.robots[0].pose.translation();
  in.past_positions[0] = {{p0.x - 2.0, p0.y}};
  const AnsObservation ob = ans_observation(in);
  const GridGeometry& g = in.static_map.geometry();
  const comap::Cell mid = g.world_to_cell({p0.x - 1.0, p0.y});  // on the segment from there to here
  EXPECT_EQ(ob.maps[0][3][(mid.y - ob.windows[0].y) / 2][(mid.x - ob.windows[0].x) / 2].item<int>(), 1);
  EXPECT_EQ(ob.maps[0][8][mid.y / 4][mid.x / 4].item<int>(), 1);
  EXPECT_EQ(ob.maps[0][3].sum().item<int>() > ans_observation(input(4)).maps[0][3].sum().item<int>(), true);
}

TEST_F(AnsTest, GoalsLandInTheCentralHalfOfTheWindowOnFourCellCentres) {
  const planning::PlanningInput in = input(4);
  const AnsObservation ob = ans_observation(in);
  const GridGeometry& g = in.static_map.geometry();
  for (const float a : {-30.0F, -1.0F, -0.2F, 0.0F, 0.3F, 2.0F, 30.0F}) {
    const comap::Cell c = g.world_to_cell(ans_goal(in, ob, 0, a, -a));
    const int dx = c.x - ob.windows[0].x, dy = c.y - ob.windows[0].y;
    EXPECT_GE(dx, kAnsWindowCells / 4) << a;
    EXPECT_LT(dx, kAnsWindowCells * 3 / 4) << a;
    EXPECT_GE(dy, kAnsWindowCells / 4) << a;
    EXPECT_LT(dy, kAnsWindowCells * 3 / 4) << a;
    EXPECT_EQ(dx % 4, 2) << a;
    EXPECT_EQ(dy % 4, 2) << a;
  }
  // 0 is the window's centre block; the sign says the direction.
  const comap::Cell zero = g.world_to_cell(ans_goal(in, ob, 0, 0.0F, 0.0F));
  EXPECT_EQ(zero.x - ob.windows[0].x, 122);
  EXPECT_GT(g.world_to_cell(ans_goal(in, ob, 0, 1.0F, 0.0F)).x, zero.x);
  EXPECT_LT(g.world_to_cell(ans_goal(in, ob, 0, 0.0F, -1.0F)).y, zero.y);
  torch::Tensor bad = torch::zeros({3, 2});
  bad[1][0] = std::nanf("");
  EXPECT_THROW((void)ans_assignment(in, ob, bad), Exception);
}

TEST_F(AnsTest, TheGaussianLogProbabilityAndEntropyAreTheClosedForms) {
  AnsOutput out{torch::tensor({{0.5, -1.0}}, torch::kFloat64), torch::tensor({0.2, 3.0}, torch::kFloat64),
                torch::zeros({1}, torch::kFloat64)};
  const torch::Tensor a = torch::tensor({{0.7, 2.0}}, torch::kFloat64);
  double expected = 0, entropy = 0;
  const double mean[2] = {0.5, -1.0}, std[2] = {0.2, 3.0}, x[2] = {0.7, 2.0};
  for (int i = 0; i < 2; ++i) {
    expected += -0.5 * std::pow((x[i] - mean[i]) / std[i], 2) - std::log(std[i]) - 0.5 * std::log(2 * M_PI);
    entropy += 0.5 + 0.5 * std::log(2 * M_PI) + std::log(std[i]);
  }
  EXPECT_NEAR(gaussian_log_prob(out, a).item<double>(), expected, 1e-12);
  EXPECT_NEAR(gaussian_entropy(out).item<double>(), entropy, 1e-12);
  at::Generator g1 = make_generator(9), g2 = make_generator(9);
  EXPECT_TRUE(torch::equal(gaussian_sample(out, g1), gaussian_sample(out, g2)));
}

TEST_F(AnsTest, AnUntrainedNetworkStartsWithTheAnsStandardDeviation) {
  AnsNetwork net;
  const AnsObservation ob = ans_observation(input(4));
  const AnsOutput out = net->forward(ob.maps, ob.headings);
  EXPECT_EQ(out.mean.sizes(), (std::vector<int64_t>{3, 2}));
  EXPECT_EQ(out.value.sizes(), (std::vector<int64_t>{3}));
  EXPECT_NEAR(out.std[0].item<double>(), std::exp(-1.0), 1e-6);
  std::size_t n = 0;
  for (const auto& p : net->actor_parameters()) n += static_cast<std::size_t>(p.numel());
  for (const auto& p : net->critic_parameters()) n += static_cast<std::size_t>(p.numel());
  EXPECT_EQ(static_cast<int64_t>(n), [&] {
    int64_t all = 0;
    for (const auto& p : net->parameters()) all += p.numel();
    return all;
  }()) << "the two optimisers' parameters are all of them";
  EXPECT_THROW((void)net->forward(torch::zeros({1, 8, 120, 120}), torch::zeros({1}, torch::kInt64)), Exception);
}

TEST_F(AnsTest, ASavedModelLoadsWithTheSameOutputsAndABadFileIsNamed) {
  torch::manual_seed(3);
  AnsNetwork net;
  net->eval();
  save_ans_network(net, dir_ / "a.pt");
  AnsNetwork loaded = read_ans_network(dir_ / "a.pt");
  const AnsObservation ob = ans_observation(input(5));
  torch::NoGradGuard no_grad;
  EXPECT_TRUE(torch::equal(net->forward(ob.maps, ob.headings).mean, loaded->forward(ob.maps, ob.headings).mean));

  auto expect_error = [](const fs::path& file, ErrorCode code, const std::string& words) {
    try {
      (void)read_ans_network(file);
      FAIL() << "no exception for " << file;
    } catch (const Exception& e) {
      EXPECT_EQ(e.code(), code) << e.what();
      EXPECT_NE(std::string(e.what()).find(file.filename().string()), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find(words), std::string::npos) << e.what();
    }
  };
  expect_error(dir_ / "nowhere.pt", ErrorCode::kNotFound, "does not exist");
  {
    std::ifstream in(dir_ / "a.pt", std::ios::binary);
    std::string bytes((std::istreambuf_iterator<char>(in)), {});
    std::ofstream(dir_ / "half.pt", std::ios::binary) << bytes.substr(0, bytes.size() / 2);
  }
  expect_error(dir_ / "half.pt", ErrorCode::kParseError, "half.pt");
  {
    torch::serialize::OutputArchive other;
    other.write("comap_format", c10::IValue(std::string("comap.neural.actor")));
    other.save_to((dir_ / "actor.pt").string());
  }
  expect_error(dir_ / "actor.pt", ErrorCode::kParseError, "comap.neural.ans");
}

TEST_F(AnsTest, ThePlannerIsDeterministicByDefaultAndSamplesBySeedAndCycle) {
  register_neural_planner();
  EXPECT_TRUE(planning::global_planner_traits("ans-cen").needs_weights);
  const auto mean = planning::make_global_planner("ans-cen", config());
  const AnsPlanner sampling(config(true), AnsSetting::kCentralised);
  planning::PlanningInput a = input(4), b = input(6);
  const auto plan = mean->plan(a);
  ASSERT_EQ(plan.goals.size(), 3u);
  for (const auto& goal : plan.goals) {
    ASSERT_TRUE(goal.has_value());
    EXPECT_TRUE(a.static_map.geometry().contains(a.static_map.geometry().world_to_cell(*goal)));
  }
  EXPECT_EQ(mean->plan(a).goals, plan.goals);
  // One batched plan for two inputs equals a plan for each.
  const planning::PlanningInput* both[] = {&a, &b};
  const auto batched = mean->plan_all({both[0], both[1]});
  EXPECT_EQ(batched[0].goals, plan.goals);
  EXPECT_EQ(batched[1].goals, mean->plan(b).goals);

  const auto drawn = sampling.plan(a);
  EXPECT_EQ(sampling.plan(a).goals, drawn.goals) << "the same seed and cycle";
  a.cycle = 1;
  EXPECT_NE(sampling.plan(a).goals, drawn.goals) << "another cycle draws again";

  Config missing = config();
  missing.planning.ans_model = (dir_ / "nowhere.pt").string();
  try {
    (void)planning::make_global_planner("ans-cen", missing);
    FAIL() << "no exception for a missing model file";
  } catch (const Exception& e) {
    EXPECT_EQ(e.code(), ErrorCode::kNotFound);
    EXPECT_NE(std::string(e.what()).find("nowhere.pt"), std::string::npos) << e.what();
  }
}

TEST_F(AnsTest, AnEpisodeRunsWithIt) {
  episode::EpisodeOptions o;
  o.planner = std::make_shared<AnsPlanner>(config(), AnsSetting::kCentralised);
  o.max_steps = 120;
  o.config.sim.threads = 1;
  episode::Episode e(sim::generate_scene("gibson-small", 1), o);
  const auto result = e.run();
  EXPECT_EQ(result.planner, "ans-cen");
  EXPECT_GT(result.global_plans, 0);
  EXPECT_GT(result.coverage_pct, result.coverage_curve.front());
}

TEST_F(AnsTest, DecentralisedEachRobotPlansAloneSeesNoOtherAndDrawsByItsName) {
  register_neural_planner();
  Config c = config(true);
  c.planning.ans_decen_model = model_.string();
  const std::shared_ptr<const planning::GlobalPlanner> decen = planning::make_global_planner("ans-decen", c);
  const auto cen = planning::make_global_planner("ans-cen", c);
  EXPECT_EQ(decen->name(), "ans-decen");
  EXPECT_TRUE(decen->decentralised());
  EXPECT_FALSE(cen->decentralised());

  // Every robot plans with the episode's seed and its own cycle: its name
  // keeps two robots from drawing the same noise.
  const planning::PlanningInput alone = input(4, 1);
  planning::PlanningInput renamed = alone;
  renamed.robots[0].id = RobotId("robot_9");
  EXPECT_NE(decen->plan(renamed).goals, decen->plan(alone).goals);
  EXPECT_EQ(cen->plan(renamed).goals, cen->plan(alone).goals) << "centralised, one draw for the fleet";

  episode::EpisodeOptions o;
  o.planner = decen;
  o.max_steps = 120;
  o.config.sim.threads = 1;
  episode::Episode e(sim::generate_scene("gibson-small", 1), o);
  const episode::Decision& first = e.step_until_decision();
  ASSERT_EQ(first.robot_inputs.size(), 3u);
  for (const auto& in : first.robot_inputs) {
    ASSERT_EQ(in.robots.size(), 1u);
    const AnsObservation ob = ans_observation(in, 0.2);
    EXPECT_EQ(ob.maps[0][2].sum().item<int64_t>(), 0) << "no other robot in its window";
    EXPECT_EQ(ob.maps[0][7].sum().item<int64_t>(), 0) << "nor on its whole map";
    EXPECT_GT(ob.maps[0][4].sum().item<int64_t>(), 0) << "itself there";
  }
  const auto result = e.run();
  EXPECT_EQ(result.planner, "ans-decen");
  EXPECT_GT(result.global_plans, 3);
  for (const auto& rec : result.robot_records) EXPECT_FALSE(rec.goals.empty()) << rec.id;

  c.planning.ans_decen_model = (dir_ / "nowhere.pt").string();
  try {
    (void)planning::make_global_planner("ans-decen", c);
    FAIL() << "no exception for a missing model file";
  } catch (const Exception& ex) {
    EXPECT_EQ(ex.code(), ErrorCode::kNotFound);
    EXPECT_NE(std::string(ex.what()).find("nowhere.pt"), std::string::npos) << ex.what();
  }
}

}  // namespace
}  // namespace comap::neural
