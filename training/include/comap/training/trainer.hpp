#pragma once
// PPO training of the NeuralCoMapping actor (NEURAL.md "PPO"): every update
// runs a round of episodes to their ends (the authors' one update per
// episode), the sampling policy choosing every robot's frontier at every
// decision, then 4 epochs x 12 minibatches of the clipped losses over all of
// the round's decisions. The round is collected in process (update()) or by
// rollout workers elsewhere (update_with(): comap-trainer over DDS); the same
// traces give the same update.
//
// A run lives in one directory: config.yaml (the effective config), log.csv
// and log.jsonl (one row per update), learning_curves.png, model.pt (the
// actor, loadable by the planner "neural") and checkpoint.pt (actor, critic,
// both optimisers and the counters). Every random draw of update u comes from
// (seed, u), so a run resumed from its checkpoint continues bit for bit.

#include <torch/torch.h>

#include <cstdint>
#include <filesystem>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "comap/core/config.hpp"
#include "comap/core/scene.hpp"
#include "comap/episode/environments.hpp"
#include "comap/neural/network.hpp"
#include "comap/planning/observation.hpp"
#include "comap/training/rollout.hpp"

namespace comap::training {

/// One update: a row of the learning log.
struct UpdateRecord {
  int update{0};                   ///< 1-based
  int episodes{0};                 ///< this update's
  int decisions{0};                ///< this update's samples
  std::int64_t env_steps{0};       ///< this update's environment steps
  std::int64_t total_env_steps{0}; ///< since the run began
  double episode_return{0}, coverage_pct{0}, steps{0};  ///< means over this update's episodes
  int truncated{0};                ///< episodes cut by training.max_steps
  double policy_loss{0}, value_loss{0}, entropy{0}, approx_kl{0}, clip_fraction{0};
  double explained_variance{0};    ///< of the returns by the critic's estimates at collection
  double rollout_s{0};             ///< stepping the episodes and choosing their actions
  double observe_s{0};             ///< of which building observations and graphs
  double forward_s{0};             ///< of which the actor's and the critic's forward passes
  double update_s{0};              ///< the PPO epochs
  double wall_s{0};                ///< the run's wall time after this update, over every resume
};

struct TrainerOptions {
  Config config;                      ///< training.*, the episode's and the planner's sections
  std::filesystem::path run_dir;
  /// Where a new run's weights start from instead of random ones: a model
  /// file (save_actor's: the actor; the critic starts fresh) or another run's
  /// checkpoint.pt (its actor and critic; optimisers and counters start
  /// fresh).
  std::filesystem::path warm_start;
  /// Called after each update (progress output); may be empty.
  std::function<void(const UpdateRecord&)> on_update;
};

class Trainer final {
 public:
  /// A new run in options.run_dir (created). Throws comap::Exception
  /// (kAlreadyExists) when the directory holds a checkpoint already: resume it
  /// or name another one. Writes config.yaml there.
  static std::unique_ptr<Trainer> start(TrainerOptions options);
  /// The run in options.run_dir from its checkpoint, under options.config
  /// (the caller reads the run's config.yaml; a resumed run may only change
  /// training.updates and training.checkpoint_every). The logs are cut back to
  /// the checkpoint's update, and config.yaml is written again with
  /// options.config. Throws comap::Exception naming the file for a
  /// missing, truncated or incompatible checkpoint.
  static std::unique_ptr<Trainer> resume(TrainerOptions options);
  ~Trainer();
  Trainer(const Trainer&) = delete;
  Trainer& operator=(const Trainer&) = delete;

  /// One round of episodes (round_tasks(config, next_update())), collected
  /// in this process, and one PPO update.
  UpdateRecord update();
  /// One PPO update from a round collected elsewhere with actor(): the
  /// traces of round_tasks(config, next_update()) that came in, in any order
  /// (the learner takes them by slot); `rollout_s` is how long the round took.
  UpdateRecord update_with(Rollout rollout, double rollout_s);
  /// Updates until training.updates are done, a checkpoint every
  /// training.checkpoint_every and after the last (with none to do, one of
  /// the weights as they are: training.updates 0 writes the initial model);
  /// `stop` (may be empty) is asked between updates, and a stop also checkpoints.
  void run(const std::function<bool()>& stop = nullptr);
  /// checkpoint.pt and model.pt, each through a temporary file renamed into place.
  void save_checkpoint() const;

  int updates_done() const { return updates_; }
  /// The update the next round is for (1-based): the version of the policy
  /// that collects it.
  int next_update() const { return updates_ + 1; }
  const Config& config() const { return options_.config; }
  neural::Actor actor() const { return actor_; }
  neural::Critic critic() const { return critic_; }
  const std::vector<UpdateRecord>& log() const { return log_; }

 private:
  explicit Trainer(TrainerOptions options);
  UpdateRecord finish_update(Rollout& rollout, double rollout_s);
  void learn(Rollout& rollout, int update_index, UpdateRecord& record);
  std::vector<float> values_of(const std::vector<const torch::Tensor*>& inputs);
  void append_log(const UpdateRecord& record) const;
  static bool is_checkpoint(const std::filesystem::path& file);
  /// `weights_only`: the actor and the critic, not the optimisers and counters.
  void load_checkpoint(const std::filesystem::path& file, bool weights_only = false);

  TrainerOptions options_;
  neural::Actor actor_{nullptr};
  neural::Critic critic_{nullptr};
  std::unique_ptr<torch::optim::Adam> actor_optimizer_, critic_optimizer_;
  std::unique_ptr<RolloutWorker> worker_;  // the in-process rounds', made at the first
  int updates_{0};
  std::int64_t total_env_steps_{0};
  double wall_s_{0};
  std::vector<UpdateRecord> log_;
};

/// A resumed run's config: the one in its config.yaml with `overrides`
/// (key=value) applied, which may change only training.updates,
/// training.checkpoint_every and log.level: its results would mean nothing
/// otherwise. Throws comap::Exception saying so.
Config resumed_config(const std::filesystem::path& run_dir, const std::vector<std::string>& overrides);

/// One update's progress line: "update 3/1000 | 4 episodes, ... | eta 2h10m".
std::string progress_line(const UpdateRecord& record, int total_updates);

/// The scene specs of training.scenes ("a,b,c"). Throws comap::Exception for
/// an empty list or an empty name.
std::vector<std::string> training_scenes(const TrainingConfig& config);

}  // namespace comap::training
