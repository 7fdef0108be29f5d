#pragma once
// The collecting half of PPO: a round's episodes, each named by a task
// (scene, spawn seed, action seed), run to their ends with the sampling
// policy, and what the learner needs of them (the samples, the rewards, how
// each ended).
//
// An episode's trace depends on its task and the actor's weights only: every
// episode draws its actions from a generator of its own, and the actor sees
// one graph per forward pass. So a round split among any number of rollout
// workers, in one process or over DDS, gives the traces one worker gives
// alone, bit for bit, and the learner the same update. The critic is not
// run here: the learner estimates the values of the samples it learns from.

#include <torch/torch.h>

#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "comap/core/config.hpp"
#include "comap/core/scene.hpp"
#include "comap/episode/environments.hpp"
#include "comap/neural/graph.hpp"
#include "comap/neural/network.hpp"
#include "comap/planning/observation.hpp"

namespace comap::training {

/// One episode of a round.
struct EpisodeTask {
  int slot{0};                   ///< its place in the round: the learner takes traces in slot order
  std::string scene;             ///< a scene spec of training.scenes
  std::uint64_t seed{0};         ///< the episode's (spawns)
  std::uint64_t action_seed{0};  ///< of its stream of sampled actions
};

/// The episodes of update `update` (1-based): training.environments of them,
/// slot k on scene (update x K + k) mod the scene count, seeds drawn from
/// (config.seed, update).
std::vector<EpisodeTask> round_tasks(const Config& config, int update);

/// The seed of one random stream of update `update` (episodes, actions,
/// minibatches), so that a resumed run draws what an unbroken one does.
enum class Stream : std::uint64_t { kEpisodes = 1, kActions = 2, kMinibatches = 3 };
std::uint64_t stream_seed(std::uint64_t seed, int update, Stream stream);

/// One decision: the graph the actor saw, what it sampled, and the critic's
/// input at that moment.
struct Sample {
  neural::Graph graph;
  std::vector<int> actions;  ///< a frontier per robot: what was done
  float log_prob{0};         ///< of the actions under the actor, summed over the robots
  /// With a teacher (training.teacher): its choice per robot, what the actor
  /// learns to give (neural::choice_of: -1 where it has none to learn);
  /// empty otherwise.
  std::vector<int> teacher_actions;
  torch::Tensor channels;    ///< [6, 120, 120] uint8 (every channel is 0 or 1): critic_channels()
};

/// One episode, collected.
struct Trace {
  int slot{0};
  std::vector<Sample> samples;
  std::vector<float> rewards;  ///< rewards[k]: what the action at sample k earned (may be one short)
  std::vector<float> periods;  ///< periods[k]: how long it lasted, its steps / planning.global_period_steps (as short)
  bool terminated{false};      ///< exploration finished; otherwise the horizon cut it
  /// Cut by the horizon after a decision: the critic's input where it
  /// stopped, whose value the return is bootstrapped from; else undefined.
  torch::Tensor bootstrap_channels;
  // How it went (the learning log's columns).
  int steps{0};
  double reward{0};
  double coverage_pct{0};
};

struct Rollout {
  std::vector<Trace> traces;  ///< in the order of the tasks
  double observe_s{0};        ///< building observations and graphs
  double forward_s{0};        ///< the actor's forward passes and the sampling
};

/// How long the action before decision `d` lasted, in planning periods: its
/// steps / planning.global_period_steps (Trace::periods, gae()).
float period_of(const episode::Decision& d, const Config& config);

/// The logits the training policy samples from and is scored on: the
/// actor's, without robot cells when planning.neural_sample_robot_cells is
/// false, divided by planning.neural_sample_temperature
/// (neural::sampling_logits). Rollouts and PPO updates both use
/// this, so a sample's log-probability is the one the update recomputes.
torch::Tensor policy_logits(const torch::Tensor& logits, const neural::GraphBatch& batch, const Config& config);

/// The critic's input of an observation, [6, 120, 120] float: obstacle,
/// frontier, robots, trajectory, explored, explorable. A pooled map smaller
/// than 120 x 120 is padded with zeros, a larger one max-pooled to fit.
torch::Tensor critic_channels(const planning::Observation& observation);

/// The episodes of a run's rounds, kept from one round to the next: each
/// scene built once, the environments made at the first round and reset to
/// every round's tasks.
class RoundEpisodes final {
 public:
  explicit RoundEpisodes(Config config) : config_(std::move(config)) {}
  /// The environments for `tasks` (one each, in order), each reset to its
  /// task's scene and seed. `policy` is never asked to plan: made with the
  /// environments, it tells them how far to march the distance fields.
  /// Throws comap::Exception for a scene it cannot build.
  episode::Environments& reset(const std::vector<EpisodeTask>& tasks,
                               const std::function<std::shared_ptr<const planning::GlobalPlanner>()>& policy);
  const Scene& scene(const std::string& spec);

 private:
  Config config_;
  std::map<std::string, Scene> scenes_;
  std::unique_ptr<episode::Environments> environments_;
};

/// The planning input where an episode stopped, for the critic's bootstrap
/// of a cut episode: the map and the robots now, without their history.
planning::PlanningInput final_input(const episode::Episode& episode, const Config& config);
/// The same for an episode with a decentralised planner: each robot's, on
/// the map it built alone.
std::vector<planning::PlanningInput> final_robot_inputs(const episode::Episode& episode, const Config& config);

/// Runs tasks' episodes side by side (episode::Environments) with a given
/// actor. Keeps its environments and built scenes from one round to the next.
/// With training.teacher, the teacher plans every decision too: a share
/// training.teacher_share of the decisions (drawn from the action seed) take
/// the teacher's goals, the others the actor's sample (DAgger's mixing).
class RolloutWorker final {
 public:
  /// `config`: the run's (episode, robots, observation, training.max_steps,
  /// training.teacher). Throws comap::Exception for an unknown teacher.
  explicit RolloutWorker(Config config);
  ~RolloutWorker();
  RolloutWorker(const RolloutWorker&) = delete;
  RolloutWorker& operator=(const RolloutWorker&) = delete;

  /// Every task's episode to its end, sampling each decision from `actor`
  /// (only read). `cancelled` (may be empty) is asked between decisions; once
  /// it says yes, no traces come back. Throws comap::Exception for a scene
  /// it cannot build.
  Rollout collect(neural::Actor actor, const std::vector<EpisodeTask>& tasks,
                  const std::function<bool()>& cancelled = nullptr);
  const Config& config() const { return config_; }

 private:
  Config config_;
  std::unique_ptr<planning::GlobalPlanner> teacher_;  // training.teacher's; null without
  RoundEpisodes episodes_;
};

}  // namespace comap::training
