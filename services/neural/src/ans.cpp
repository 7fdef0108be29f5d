#include "comap/neural/ans.hpp"

#include <torch/torch.h>

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>

#include "comap/core/paths.hpp"
#include "comap/core/result.hpp"
#include "comap/neural/archive.hpp"
#include "comap/neural/policy.hpp"
#include "comap/planning/observation.hpp"

namespace comap::neural {

namespace {

constexpr int kLocalPool = 2;   // the window's 240 cells to the input's 120
constexpr int kGlobalPool = 4;  // the paper's 480-cell map to 120
constexpr int kGoalBlock = 4;   // goals snap to the centres of 4-cell blocks
constexpr int kFlatFeatures = 32 * 15 * 15;
constexpr int kHeadingDim = 8;
constexpr double kLogStdOffset = 1.0;  // std = exp(log_std - 1), as the ANS code's Gaussian

/// The full-resolution layers every robot's input is cut from.
struct Layers {
  cv::Mat obstacle, explored, trajectory;  // CV_8UC1, the map's size
  std::vector<cv::Mat> robots;             // one footprint per robot
};

cv::Mat grid_mat(const GridMap<std::uint8_t>& grid) {
  const auto& g = grid.geometry();
  return cv::Mat(g.height, g.width, CV_8UC1, const_cast<std::uint8_t*>(grid.data().data())).clone();
}

Layers layers_of(const planning::PlanningInput& in, double dilation_m) {
  const OccupancyMap& map = in.static_map;
  const GridGeometry& g = map.geometry();
  Layers l;
  l.obstacle = grid_mat(map.occupied()) & grid_mat(map.explored());
  const int r = static_cast<int>(std::floor(dilation_m / g.resolution + 1e-9));
  if (r > 0) {
    const cv::Mat disc = cv::getStructuringElement(cv::MORPH_ELLIPSE, cv::Size(2 * r + 1, 2 * r + 1));
    cv::dilate(l.obstacle, l.obstacle, disc);
  }
  l.explored = grid_mat(map.explored());
  GridMap<std::uint8_t> trajectory(g, 0);
  const double footprint = std::max(in.robot_radius_m, g.resolution);
  for (std::size_t i = 0; i < in.robots.size(); ++i) {
    const Point2 now = in.robots[i].pose.translation();
    std::vector<Point2> path = i < in.past_positions.size() ? in.past_positions[i] : std::vector<Point2>{};
    path.push_back(now);
    for (std::size_t k = 1; k < path.size(); ++k) planning::mark_trajectory(trajectory, path[k - 1], path[k]);
    if (path.size() == 1) planning::mark_trajectory(trajectory, now, now);
    cv::Mat robot(g.height, g.width, CV_8UC1, cv::Scalar(0));
    for_each_cell_in_disc(g, now, footprint, [&](comap::Cell c) { robot.at<std::uint8_t>(c.y, c.x) = 1; });
    l.robots.push_back(robot);
  }
  l.trajectory = grid_mat(trajectory);
  return l;
}

/// 1 where any cell of the pool x pool block is nonzero; out [side, side]
/// from `src` starting at map cell (x0, y0), cells off the map 0.
void pool_window(const cv::Mat& src, int x0, int y0, int pool, float* out) {
  for (int i = 0; i < kAnsSide; ++i)
    for (int j = 0; j < kAnsSide; ++j) {
      std::uint8_t v = 0;
      for (int dy = 0; dy < pool && !v; ++dy) {
        const int y = y0 + i * pool + dy;
        if (y < 0 || y >= src.rows) continue;
        for (int dx = 0; dx < pool && !v; ++dx) {
          const int x = x0 + j * pool + dx;
          if (x >= 0 && x < src.cols) v = src.at<std::uint8_t>(y, x);
        }
      }
      out[i * kAnsSide + j] = v ? 1.0F : 0.0F;
    }
}

/// The whole map max-pooled by 4, then to 120 x 120 (adaptive max-pool for a
/// larger map, zero padding for a smaller one). [120, 120] float.
torch::Tensor whole_map(const cv::Mat& src) {
  const int h = (src.rows + kGlobalPool - 1) / kGlobalPool, w = (src.cols + kGlobalPool - 1) / kGlobalPool;
  torch::Tensor pooled = torch::zeros({h, w});
  float* p = pooled.data_ptr<float>();
  for (int y = 0; y < src.rows; ++y) {
    const std::uint8_t* row = src.ptr<std::uint8_t>(y);
    for (int x = 0; x < src.cols; ++x)
      if (row[x]) p[(y / kGlobalPool) * w + x / kGlobalPool] = 1.0F;
  }
  if (h > kAnsSide || w > kAnsSide)
    pooled = std::get<0>(torch::adaptive_max_pool2d(pooled.unsqueeze(0), {std::min(h, kAnsSide), std::min(w, kAnsSide)}))
                 .squeeze(0);
  torch::Tensor out = torch::zeros({kAnsSide, kAnsSide});
  out.slice(0, 0, pooled.size(0)).slice(1, 0, pooled.size(1)).copy_(pooled);
  return out;
}

int heading_bin(double theta) {
  const double degrees = theta * 180.0 / M_PI;
  const int bin = static_cast<int>(std::floor((degrees + 180.0) / 5.0));
  return ((bin % kHeadingBins) + kHeadingBins) % kHeadingBins;
}

}  // namespace

AnsObservation ans_observation(const planning::PlanningInput& in, double dilation_m) {
  const std::size_t R = in.robots.size();
  if (R == 0) throw Exception(ErrorCode::kInvalidArgument, "ans observation: a planning input without robots");
  const GridGeometry& g = in.static_map.geometry();
  const Layers l = layers_of(in, dilation_m);
  cv::Mat all_robots(g.height, g.width, CV_8UC1, cv::Scalar(0));
  for (const auto& m : l.robots) all_robots |= m;

  AnsObservation ob;
  torch::Tensor maps = torch::zeros({static_cast<int64_t>(R), kAnsChannels, kAnsSide, kAnsSide});
  const torch::Tensor global_obstacle = whole_map(l.obstacle), global_explored = whole_map(l.explored),
                      global_trajectory = whole_map(l.trajectory);
  ob.headings = torch::empty({static_cast<int64_t>(R)}, torch::kInt64);
  for (std::size_t r = 0; r < R; ++r) {
    const auto i = static_cast<int64_t>(r);
    const comap::Cell centre = g.world_to_cell(in.robots[r].pose.translation());
    const comap::Cell corner{centre.x - kAnsWindowCells / 2, centre.y - kAnsWindowCells / 2};
    ob.windows.push_back(corner);
    const cv::Mat others = all_robots & ~l.robots[r];
    const cv::Mat* local[4] = {&l.obstacle, &l.explored, &others, &l.trajectory};
    for (int c = 0; c < 4; ++c) pool_window(*local[c], corner.x, corner.y, kLocalPool, maps[i][c].data_ptr<float>());
    maps[i][4].copy_(whole_map(l.robots[r]));
    maps[i][5].copy_(global_obstacle);
    maps[i][6].copy_(global_explored);
    maps[i][7].copy_(whole_map(others));
    maps[i][8].copy_(global_trajectory);
    ob.headings[i] = heading_bin(in.robots[r].pose.theta);
  }
  ob.maps = maps.to(torch::kUInt8);
  return ob;
}

// ---------------------------------------------------------------- network

AnsNetworkImpl::AnsNetworkImpl() {
  namespace nn = torch::nn;
  auto conv = [](int64_t in, int64_t out) { return nn::Conv2d(nn::Conv2dOptions(in, out, 3).padding(1)); };
  trunk_ = register_module(
      "trunk", nn::Sequential(conv(kAnsChannels, 32), nn::ReLU(), nn::MaxPool2d(2), conv(32, 64), nn::ReLU(),
                              nn::MaxPool2d(2), conv(64, 128), nn::ReLU(), nn::MaxPool2d(2), conv(128, 64), nn::ReLU(),
                              conv(64, 32), nn::ReLU(), nn::Flatten()));
  heading_ = register_module("heading", nn::Embedding(kHeadingBins, kHeadingDim));
  features_ = register_module("features", nn::Sequential(nn::Linear(kFlatFeatures + kHeadingDim, 512), nn::ReLU(),
                                                         nn::Linear(512, 256), nn::ReLU()));
  mean_ = register_module("mean", nn::Linear(256, 2));
  value_ = register_module("value", nn::Linear(256, 1));
  log_std_ = register_parameter("log_std", torch::zeros({2}));
}

AnsOutput AnsNetworkImpl::forward(const torch::Tensor& maps, const torch::Tensor& headings) {
  if (maps.dim() != 4 || maps.size(1) != kAnsChannels || maps.size(2) != kAnsSide || maps.size(3) != kAnsSide ||
      headings.dim() != 1 || headings.size(0) != maps.size(0))
    throw Exception(ErrorCode::kInvalidArgument, "ans network: expected maps [N, 9, 120, 120] and headings [N]");
  const torch::Tensor x = torch::cat({trunk_->forward(maps.to(torch::kFloat32)), heading_->forward(headings)}, 1);
  const torch::Tensor f = features_->forward(x);
  return {mean_->forward(f), (log_std_ - kLogStdOffset).exp(), value_->forward(f).squeeze(1)};
}

std::vector<torch::Tensor> AnsNetworkImpl::actor_parameters() {
  std::vector<torch::Tensor> out = trunk_->parameters();
  for (const auto& p : mean_->parameters()) out.push_back(p);
  out.push_back(log_std_);
  return out;
}

std::vector<torch::Tensor> AnsNetworkImpl::critic_parameters() {
  std::vector<torch::Tensor> out = heading_->parameters();
  for (const auto& p : features_->parameters()) out.push_back(p);
  for (const auto& p : value_->parameters()) out.push_back(p);
  return out;
}

torch::Tensor gaussian_log_prob(const AnsOutput& out, const torch::Tensor& actions) {
  const torch::Tensor z = (actions - out.mean) / out.std;
  return (-0.5 * z.pow(2) - out.std.log() - 0.5 * std::log(2 * M_PI)).sum(1);
}

torch::Tensor gaussian_entropy(const AnsOutput& out) {
  return (0.5 + 0.5 * std::log(2 * M_PI) + out.std.log()).sum().expand({out.mean.size(0)});
}

torch::Tensor gaussian_sample(const AnsOutput& out, at::Generator& generator) {
  return out.mean + out.std * torch::randn(out.mean.sizes(), generator, out.mean.options());
}

// ---------------------------------------------------------------- goals

Point2 ans_goal(const planning::PlanningInput& in, const AnsObservation& ob, std::size_t r, float a_x, float a_y) {
  const GridGeometry& g = in.static_map.geometry();
  auto offset = [](float a) {
    const double s = 1.0 / (1.0 + std::exp(-2.0 * static_cast<double>(a)));
    // A saturated sigmoid reads 1 exactly: the half-open central half's last cell.
    const int cell = std::min(static_cast<int>(std::floor(((s - 0.5) / 2 + 0.5) * kAnsWindowCells)),
                              kAnsWindowCells * 3 / 4 - 1);
    return cell / kGoalBlock * kGoalBlock + kGoalBlock / 2;
  };
  const comap::Cell c{std::clamp(ob.windows[r].x + offset(a_x), 0, g.width - 1),
               std::clamp(ob.windows[r].y + offset(a_y), 0, g.height - 1)};
  return g.cell_center(c);
}

planning::Assignment ans_assignment(const planning::PlanningInput& in, const AnsObservation& ob,
                                    const torch::Tensor& actions) {
  const std::size_t R = in.robots.size();
  if (actions.dim() != 2 || actions.size(0) != static_cast<int64_t>(R) || actions.size(1) != 2)
    throw Exception(ErrorCode::kInvalidArgument, "ans planner: actions must be [" + std::to_string(R) + ", 2]");
  const torch::Tensor a = actions.to(torch::kFloat32).contiguous();
  const auto acc = a.accessor<float, 2>();
  planning::Assignment out;
  for (std::size_t r = 0; r < R; ++r) {
    const float ax = acc[static_cast<int64_t>(r)][0], ay = acc[static_cast<int64_t>(r)][1];
    if (!std::isfinite(ax) || !std::isfinite(ay))
      throw Exception(ErrorCode::kInvalidArgument, "ans planner: robot " + std::to_string(r) + "'s action is not finite");
    out.goals.emplace_back(ans_goal(in, ob, r, ax, ay));
    out.nodes.push_back(-1);  // a regressed goal, on no frontier node
    out.reasons.emplace_back();
  }
  return out;
}

// ---------------------------------------------------------------- model file

namespace {

constexpr const char* kAnsFormat = "comap.neural.ans";
constexpr std::int64_t kAnsFormatVersion = 1;

std::string quoted(const std::filesystem::path& file) { return "ANS model file '" + file.string() + "'"; }

}  // namespace

void save_ans_network(const AnsNetwork& network, const std::filesystem::path& file) {
  torch::serialize::OutputArchive archive;
  archive.write("comap_format", c10::IValue(std::string(kAnsFormat)));
  archive.write("comap_format_version", c10::IValue(kAnsFormatVersion));
  archive.write("comap_architecture", c10::IValue(std::string(kAnsArchitecture)));
  network->save(archive);
  save_archive(archive, file, quoted(file));
}

AnsNetwork read_ans_network(const std::filesystem::path& file) {
  const std::string what = quoted(file);
  auto archive = load_archive(file, what, "an ANS model written by comap train (training.policy ans-cen or ans-decen)", "model archive");
  c10::IValue format, version, architecture;
  if (!archive.try_read("comap_format", format) || !format.isString() || format.toStringRef() != kAnsFormat ||
      !archive.try_read("comap_format_version", version) || !version.isInt() ||
      !archive.try_read("comap_architecture", architecture) || !architecture.isString())
    throw Exception(ErrorCode::kParseError, what + " has no ANS model header; expected format '" +
                                                std::string(kAnsFormat) + "' with a format version and an architecture");
  if (version.toInt() != kAnsFormatVersion)
    throw Exception(ErrorCode::kInvalidArgument, what + " has format version " + std::to_string(version.toInt()) +
                                                     ", expected " + std::to_string(kAnsFormatVersion));
  if (architecture.toStringRef() != kAnsArchitecture)
    throw Exception(ErrorCode::kInvalidArgument, what + " holds architecture '" + architecture.toStringRef() +
                                                     "', expected '" + kAnsArchitecture + "'");
  AnsNetwork network;
  try {
    network->load(archive);
  } catch (const c10::Error& e) {
    throw Exception(ErrorCode::kParseError, what + ": its weights do not fit: " + first_line(e.what_without_backtrace()));
  }
  network->eval();
  return network;
}

const char* ans_planner_name(AnsSetting setting) {
  return setting == AnsSetting::kDecentralised ? "ans-decen" : "ans-cen";
}

std::filesystem::path default_ans_model_file(AnsSetting setting) {
  const std::string name = ans_planner_name(setting);
  const std::string relative = "models/" + name + ".pt";
  const std::filesystem::path in_sources = std::filesystem::path(COMAP_SOURCE_MODELS_DIR) / (name + ".pt");
  if (auto found = find_shared_file(relative, in_sources); !found.empty()) return found;
  std::string looked;
  for (const auto& p : shared_file_places(relative, in_sources)) looked += (looked.empty() ? "" : ", ") + p.string();
  const std::string key = setting == AnsSetting::kDecentralised ? "planning.ans_decen_model" : "planning.ans_model";
  throw Exception(ErrorCode::kNotFound, name + " planner: no model file (looked at " + looked +
                                            "): name one with --set " + key + "=FILE, or train one with comap " +
                                            "train --set training.policy=" + name);
}

// ---------------------------------------------------------------- planner

namespace {

std::filesystem::path model_of(const Config& c, AnsSetting setting) {
  const std::string& named = setting == AnsSetting::kDecentralised ? c.planning.ans_decen_model : c.planning.ans_model;
  return named.empty() ? default_ans_model_file(setting) : std::filesystem::path(named);
}

/// A plan's draws come from its episode's seed and cycle alone (GlobalPlanner's
/// contract); a decentralised robot's from its name too, since every robot
/// plans alone, with the same seed and perhaps the same cycle as another.
at::Generator generator_for(const planning::PlanningInput& in, bool decentralised) {
  std::uint64_t mixed = in.seed * 0x9E3779B97F4A7C15ULL + static_cast<std::uint64_t>(in.cycle) * 0xBF58476D1CE4E5B9ULL;
  if (decentralised)
    for (const char ch : in.robots.front().id.str()) mixed = (mixed ^ static_cast<unsigned char>(ch)) * 0x100000001B3ULL;
  return make_generator(mixed ^ 0x616E732D63656EULL);  // "ans-cen"
}

}  // namespace

AnsPlanner::AnsPlanner(const Config& config, AnsSetting setting)
    : AnsPlanner(read_ans_network(model_of(config, setting)), config, setting) {}

AnsPlanner::AnsPlanner(AnsNetwork network, const Config& config, AnsSetting setting)
    : network_(std::move(network)),
      setting_(setting),
      sample_(config.planning.neural_sample),
      obstacle_dilation_m_(planning::ObservationOptions::from(config).obstacle_dilation_m) {
  if (!network_) throw Exception(ErrorCode::kInvalidArgument, name() + " planner: no network");
}

planning::Assignment AnsPlanner::plan(const planning::PlanningInput& input) const { return plan_all({&input}).front(); }

std::vector<planning::Assignment> AnsPlanner::plan_all(const std::vector<const planning::PlanningInput*>& inputs) const {
  std::vector<planning::Assignment> out(inputs.size());
  std::vector<AnsObservation> observations;
  std::vector<std::size_t> planned;
  for (std::size_t i = 0; i < inputs.size(); ++i) {
    if (inputs[i]->robots.empty()) continue;
    observations.push_back(ans_observation(*inputs[i], obstacle_dilation_m_));
    planned.push_back(i);
  }
  if (planned.empty()) return out;
  std::vector<torch::Tensor> maps, headings;
  for (const auto& ob : observations) maps.push_back(ob.maps), headings.push_back(ob.headings);
  c10::InferenceMode inference;
  // forward() only reads the weights; libtorch's is not const.
  const AnsOutput result = const_cast<AnsNetworkImpl&>(*network_).forward(torch::cat(maps), torch::cat(headings));
  int64_t at = 0;
  for (std::size_t k = 0; k < planned.size(); ++k) {
    const int64_t R = observations[k].maps.size(0);
    AnsOutput mine{result.mean.slice(0, at, at + R), result.std, result.value.slice(0, at, at + R)};
    at += R;
    torch::Tensor actions = mine.mean;
    if (sample_) {
      at::Generator gen = generator_for(*inputs[planned[k]], decentralised());
      actions = gaussian_sample(mine, gen);
    }
    out[planned[k]] = ans_assignment(*inputs[planned[k]], observations[k], actions);
  }
  return out;
}

}  // namespace comap::neural
