#pragma once
// The ANS baseline (the paper's 5.2; NEURAL.md "ANS baselines"): Active
// Neural SLAM's global policy, a CNN over a robot's local window and the
// whole map that regresses its goal as a 2-d Gaussian, squashed into the
// central half of the window.
//
// ANS-Cen ("ans-cen"), as the paper adapts it to a fleet: every robot's input
// is cut from the fleet's fused map and shows where the other robots are; the
// robots' inputs are stacked into one batch through one network (shared
// weights, as in the authors' code, so any number of robots), every robot's
// goal regressed in the same pass and their log-probabilities summed into
// the fleet's. Its value head, on the same features, is PPO's critic: the
// fleet's value is the mean of the robots'.
//
// ANS-DeCen ("ans-decen"), the paper's decentralised setting: the same
// network, each robot alone on the map it built from its own frames, without
// communication. The episode keeps a map per robot and plans each on its own
// (GlobalPlanner::decentralised): its input shows no other robot, and its
// trajectory is its own.
//
// A robot's input, 9 channels of 120 x 120 (0 or 1):
//   0-3  its 240 x 240-cell window (24 m at 10 cm, centred on it) max-pooled
//        by 2: obstacles (dilated 20 cm), explored, the other robots, the
//        fleet's trajectory;
//   4-8  the whole map max-pooled by 4 (a map over 480 cells a side is
//        max-pooled further to fit, a smaller one padded with zeros): its
//        own position, obstacles, explored, the other robots, the trajectory;
// and its heading in 72 bins of 5 degrees, embedded in 8 values.
// The window's centre is always the robot, so its own position is drawn on
// the whole map, where it says where the robot is. The trajectory is drawn
// from the planning input alone (segments between the robots' positions at
// each planning cycle and now), so that a plan depends on its input only.

#include <torch/nn/module.h>
#include <torch/nn/modules/container/sequential.h>
#include <torch/nn/modules/embedding.h>
#include <torch/nn/modules/linear.h>
#include <torch/nn/pimpl.h>

#include <ATen/core/Generator.h>

#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "comap/core/config.hpp"
#include "comap/planning/global_planner.hpp"

namespace comap::neural {

inline constexpr int kAnsChannels = 9;
inline constexpr int kAnsSide = 120;      ///< of every input channel
inline constexpr int kAnsWindowCells = 240;  ///< the local window's side, in map cells
inline constexpr int kHeadingBins = 72;

/// The ANS input of a planning input's robots.
struct AnsObservation {
  torch::Tensor maps;      ///< [R, 9, 120, 120] uint8
  torch::Tensor headings;  ///< [R] int64 in [0, 72)
  /// Per robot, the map cell (x, y) of its window's first corner (may lie
  /// off the map; cells off the map read 0).
  std::vector<comap::Cell> windows;
};

/// Throws comap::Exception (kInvalidArgument) for an input without robots.
AnsObservation ans_observation(const planning::PlanningInput& input, double obstacle_dilation_m = 0.2);

/// What the network gives for N robot inputs.
struct AnsOutput {
  torch::Tensor mean;   ///< [N, 2] of the Gaussian, before the squashing
  torch::Tensor std;    ///< [2] exp(log_std - 1), the same for every robot
  torch::Tensor value;  ///< [N] each robot's estimate of the fleet's return
};

/// The architecture name in a model file.
inline constexpr const char* kAnsArchitecture =
    "ans-global-policy c9x120 conv32p-64p-128p-64-32 heading72x8 fc512-256 gaussian2 value";

/// Conv 9-32, 32-64, 64-128 (3 x 3, padding 1, ReLU, a 2 x 2 max-pool after
/// each), 128-64, 64-32 (ReLU), flattened to 7200; with the heading's
/// embedding 7208 -> 512 -> 256 (ReLU); the Gaussian's mean 256 -> 2 and a
/// learned log std (0 at the start); the value 256 -> 1.
class AnsNetworkImpl : public torch::nn::Module {
 public:
  AnsNetworkImpl();
  /// maps [N, 9, 120, 120] (any dtype; read as float 0/1), headings [N] int64.
  AnsOutput forward(const torch::Tensor& maps, const torch::Tensor& headings);

  /// The two optimisers' parameters, split as the authors' code splits
  /// them: the actor's are the convolutions and the Gaussian (its mean and
  /// log std), the critic's the heading embedding, the 512 and 256 layers and
  /// the value (so the shared features learn at the critic's rate).
  std::vector<torch::Tensor> actor_parameters();
  std::vector<torch::Tensor> critic_parameters();

 private:
  torch::nn::Sequential trunk_{nullptr};
  torch::nn::Embedding heading_{nullptr};
  torch::nn::Sequential features_{nullptr};
  torch::nn::Linear mean_{nullptr}, value_{nullptr};
  torch::Tensor log_std_;
};
TORCH_MODULE(AnsNetwork);

/// [N]: log N(actions | mean, std), summed over the 2 dimensions. actions [N, 2].
torch::Tensor gaussian_log_prob(const AnsOutput& out, const torch::Tensor& actions);
/// [N]: the Gaussian's entropy, summed over the 2 dimensions.
torch::Tensor gaussian_entropy(const AnsOutput& out);
/// [N, 2]: mean + std x a standard normal draw from `generator`.
torch::Tensor gaussian_sample(const AnsOutput& out, at::Generator& generator);

/// Robot r's goal for action (a_x, a_y): sigmoid(2a) squashed into the
/// central half of its window ((s - 0.5) / 2 + 0.5 of the window's side),
/// snapped to the centre of its 4-cell block and clamped to the map.
Point2 ans_goal(const planning::PlanningInput& input, const AnsObservation& observation, std::size_t r, float a_x,
                float a_y);
/// Every robot's goal for actions [R, 2].
planning::Assignment ans_assignment(const planning::PlanningInput& input, const AnsObservation& observation,
                                    const torch::Tensor& actions);

/// The network's model file: kAnsArchitecture, format "comap.neural.ans"
/// version 1, the weights; written through a temporary file.
void save_ans_network(const AnsNetwork& network, const std::filesystem::path& file);
/// Throws comap::Exception naming the file and what was expected: kNotFound,
/// kParseError (truncated, foreign, weights that do not fit),
/// kInvalidArgument (another format version or architecture).
AnsNetwork read_ans_network(const std::filesystem::path& file);

enum class AnsSetting { kCentralised, kDecentralised };

/// "ans-cen" or "ans-decen".
const char* ans_planner_name(AnsSetting setting);

/// models/ans-cen.pt (or models/ans-decen.pt) beside the programs or in the
/// source tree; throws comap::Exception (kNotFound) naming the places looked at.
std::filesystem::path default_ans_model_file(AnsSetting setting = AnsSetting::kCentralised);

/// The global planners "ans-cen" and "ans-decen": the mean goal of every
/// robot by default, drawn from the Gaussian with planning.neural_sample.
class AnsPlanner final : public planning::GlobalPlanner {
 public:
  /// From planning.ans_model or planning.ans_decen_model (empty:
  /// default_ans_model_file()); throws as read_ans_network.
  AnsPlanner(const Config& config, AnsSetting setting);
  /// Plans with a given network (the one being trained); it is only read.
  AnsPlanner(AnsNetwork network, const Config& config, AnsSetting setting = AnsSetting::kCentralised);

  std::string name() const override { return ans_planner_name(setting_); }
  bool decentralised() const override { return setting_ == AnsSetting::kDecentralised; }
  planning::Assignment plan(const planning::PlanningInput& input) const override;
  std::vector<planning::Assignment> plan_all(const std::vector<const planning::PlanningInput*>& inputs) const override;
  /// It reads no distance field: the fields need only say whether a frontier
  /// is reachable (the termination test), which a short horizon answers.
  float field_horizon_m() const override { return 1.0F; }

 private:
  AnsNetwork network_;
  AnsSetting setting_;
  bool sample_{false};
  double obstacle_dilation_m_{0.2};
};

}  // namespace comap::neural
