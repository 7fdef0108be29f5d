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
#include "comap/training/ppo.hpp"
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
  /// cosine() of the actor's gradients from the round's first and second
  /// half of episodes, before the update; 0 with fewer than 2 episodes
  double gradient_cosine{0};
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

/// What every training run is, whatever policy it trains: one directory
/// (config.yaml, log.csv, log.jsonl, learning_curves.png, model.pt,
/// checkpoint.pt), updates counted from 1, a checkpoint every
/// training.checkpoint_every and after the last.
class TrainingRun {
 public:
  virtual ~TrainingRun();
  TrainingRun(const TrainingRun&) = delete;
  TrainingRun& operator=(const TrainingRun&) = delete;

  /// One round of episodes (round_tasks(config, next_update())), collected
  /// in this process, and one PPO update.
  virtual UpdateRecord update() = 0;
  /// checkpoint.pt and model.pt, each through a temporary file renamed into place.
  virtual void save_checkpoint() const = 0;
  /// Updates until training.updates are done, a checkpoint every
  /// training.checkpoint_every and after the last (with none to do, one of
  /// the weights as they are: training.updates 0 writes the initial model);
  /// `stop` (may be empty) is asked between updates, and a stop also checkpoints.
  void run(const std::function<bool()>& stop = nullptr);

  int updates_done() const { return updates_; }
  /// The update the next round is for (1-based): the version of the policy
  /// that collects it.
  int next_update() const { return updates_ + 1; }
  const Config& config() const { return options_.config; }
  const std::vector<UpdateRecord>& log() const { return log_; }

 protected:
  explicit TrainingRun(TrainerOptions options);
  /// Throws comap::Exception (kAlreadyExists) when `dir` holds a checkpoint
  /// already; creates it otherwise.
  static void claim_run_dir(const std::filesystem::path& dir);
  /// A new run's config.yaml and empty logs.
  void write_new_run_files() const;
  /// A resumed run, its counters loaded: the logs cut back to them,
  /// config.yaml written again (its updates may have changed).
  void reopen_run_files() const;
  /// The counters and the logs after update `record.update`, whose rollout_s
  /// and update_s are set; calls on_update.
  void finish_record(UpdateRecord& record);
  /// learning_curves.png from log.csv (never an error: a figure is a view).
  void write_learning_curves() const;
  /// A checkpoint's header (`format`, `version`, the architecture) and the
  /// run's counters.
  void write_checkpoint_header(torch::serialize::OutputArchive& archive, const char* format, std::int64_t version,
                               const std::string& architecture) const;
  /// Throws comap::Exception naming `what` for another format (kParseError)
  /// or version (kInvalidArgument); the caller checks the architecture.
  static void check_checkpoint_format(torch::serialize::InputArchive& archive, const char* format, std::int64_t version,
                                      const std::string& what);
  /// Whether `file` is a checkpoint of `format` (otherwise, say, a model file).
  static bool is_checkpoint(const std::filesystem::path& file, const char* format);
  /// The counters of a checkpoint; throws comap::Exception (kParseError) naming `what` when they are missing.
  void read_counters(torch::serialize::InputArchive& archive, const std::string& what);

  TrainerOptions options_;
  int updates_{0};
  std::int64_t total_env_steps_{0};
  double wall_s_{0};
  std::vector<UpdateRecord> log_;
};

/// One finished episode in an update's record; average_episodes() turns the
/// sums into the log's means.
void add_episode(UpdateRecord& record, int steps, double reward, double coverage_pct, bool terminated);
void average_episodes(UpdateRecord& record);
/// One minibatch's losses in an update's record; average_losses() over the minibatches.
void add_loss(UpdateRecord& record, const PpoLoss& loss);
void average_losses(UpdateRecord& record, int minibatches);

/// The NeuralCoMapping actor's run (training.policy neural).
class Trainer final : public TrainingRun {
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
  ~Trainer() override;

  UpdateRecord update() override;
  /// One PPO update from a round collected elsewhere with actor(): the
  /// traces of round_tasks(config, next_update()) that came in, in any order
  /// (the learner takes them by slot); `rollout_s` is how long the round took.
  UpdateRecord update_with(Rollout rollout, double rollout_s);
  void save_checkpoint() const override;

  neural::Actor actor() const { return actor_; }
  neural::Critic critic() const { return critic_; }

 private:
  /// Throws comap::Exception (kInvalidArgument) for a training.policy other than neural.
  explicit Trainer(TrainerOptions options);
  UpdateRecord finish_update(Rollout& rollout, double rollout_s);
  void learn(Rollout& rollout, int update_index, UpdateRecord& record);
  std::vector<float> values_of(const std::vector<const torch::Tensor*>& inputs);
  /// `weights_only`: the actor and the critic, not the optimisers and counters.
  void load_checkpoint(const std::filesystem::path& file, bool weights_only = false);

  neural::Actor actor_{nullptr};
  neural::Critic critic_{nullptr};
  std::unique_ptr<torch::optim::Adam> actor_optimizer_, critic_optimizer_;
  std::unique_ptr<RolloutWorker> worker_;  // the in-process rounds', made at the first
};

/// A new run, or the one in options.run_dir resumed, of the policy its
/// config's training.policy names: Trainer for neural, AnsTrainer
/// (ans_trainer.hpp) for ans-cen and ans-decen.
std::unique_ptr<TrainingRun> start_training(TrainerOptions options);
std::unique_ptr<TrainingRun> resume_training(TrainerOptions options);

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
