#pragma once
// PPO training of the ANS baselines' network (training.policy ans-cen or
// ans-decen; neural/ans.hpp) with the method's PPO, environments and budget: the same
// rounds of episodes (round_tasks), GAE, clipped losses, epochs and
// minibatches, the same run directory (config.yaml, the logs, model.pt and
// checkpoint.pt) and resume bit for bit.
//
// One network holds the policy and the value on shared features (ANS's
// actor-critic); its two Adam optimisers split the parameters as the
// authors' code does (AnsNetworkImpl::actor_parameters), the actor's at
// training.actor_lr and the critic's at training.critic_lr, each clipped on
// its own. The fleet's value is the mean of its robots' estimates (for
// ans-decen, of the robots whose plans were due, each from its own map). It
// trains in process only (comap train without --workers).

#include <torch/torch.h>

#include <memory>
#include <vector>

#include "comap/neural/ans.hpp"
#include "comap/training/rollout.hpp"
#include "comap/training/trainer.hpp"

namespace comap::training {

/// One decision of an ANS episode.
struct AnsSample {
  torch::Tensor maps;      ///< [R, 9, 120, 120] uint8
  torch::Tensor headings;  ///< [R] int64
  torch::Tensor actions;   ///< [R, 2] the Gaussian's draws, before the squashing
  float log_prob{0};       ///< summed over the robots
};

/// One ANS episode, collected.
struct AnsTrace {
  std::vector<AnsSample> samples;
  std::vector<float> rewards;  ///< rewards[k]: what the actions at sample k earned (may be one short)
  std::vector<float> periods;  ///< periods[k]: how long they lasted, in planning periods (as short; Trace::periods)
  bool terminated{false};
  /// Cut by the horizon after a decision: the input where it stopped (maps
  /// undefined otherwise), whose value the return is bootstrapped from.
  AnsSample bootstrap;
  int steps{0};
  double reward{0};
  double coverage_pct{0};
};

class AnsTrainer final : public TrainingRun {
 public:
  /// As Trainer::start; a warm start names an ANS model file or an ANS
  /// run's checkpoint.pt.
  static std::unique_ptr<AnsTrainer> start(TrainerOptions options);
  /// As Trainer::resume.
  static std::unique_ptr<AnsTrainer> resume(TrainerOptions options);
  ~AnsTrainer() override;

  UpdateRecord update() override;
  void save_checkpoint() const override;
  neural::AnsNetwork network() const { return network_; }

 private:
  explicit AnsTrainer(TrainerOptions options);
  std::vector<AnsTrace> collect(int update, double& forward_s, double& observe_s);
  void learn(std::vector<AnsTrace>& traces, int update, UpdateRecord& record);
  /// The fleet's value (the mean over its robots) of each sample, in chunks of a fixed size.
  std::vector<float> values_of(const std::vector<const AnsSample*>& samples);
  void load_checkpoint(const std::filesystem::path& file, bool weights_only = false);

  neural::AnsSetting setting_{neural::AnsSetting::kCentralised};
  neural::AnsNetwork network_{nullptr};
  std::unique_ptr<torch::optim::Adam> actor_optimizer_, critic_optimizer_;
  RoundEpisodes episodes_;
};

}  // namespace comap::training
