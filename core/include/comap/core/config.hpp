#pragma once
// Configuration: one plain struct per component, every field defaulted to the
// paper's value (section 5.1 of NeuralCoMapping, or the authors' code where
// marked), loadable from YAML and overridable by `key.path=value` strings.
//
// Each struct lists its fields once, in `visit()`, with the check a value must
// pass; the YAML reader, the writer of the effective config and the override
// parser are all visitors over that one list, so a new field is one line.

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

namespace comap {

/// The check a config value must pass, with the words a user reads on failure.
template <class T>
struct Check {
  std::function<bool(const T&)> ok;
  std::string expected;  ///< e.g. "a number > 0"
};

std::string format_number(double v);

template <class T>
Check<T> any_value() {
  return {[](const T&) { return true; }, ""};
}
template <class T>
Check<T> at_least(T lo) {
  return {[lo](const T& v) { return v >= lo; }, ">= " + format_number(static_cast<double>(lo))};
}
template <class T>
Check<T> greater_than(T lo) {
  return {[lo](const T& v) { return v > lo; }, "> " + format_number(static_cast<double>(lo))};
}
template <class T>
Check<T> in_range(T lo, T hi) {
  return {[lo, hi](const T& v) { return v >= lo && v <= hi; },
          "in [" + format_number(static_cast<double>(lo)) + ", " + format_number(static_cast<double>(hi)) + "]"};
}
Check<std::string> one_of(std::vector<std::string> choices);

/// The paper's map side: 480 x 480 cells of 10 cm (48 x 48 m).
inline constexpr int kPaperMapCells = 480;
/// The largest map side. Every grid of an episode (the fused map, its copies
/// in the planning input, one float field per robot, the fast march's
/// buffers) grows with the cell count, and 2048 x 2048 (4.2 M cells, 205 m at
/// 10 cm) holds 18 times the paper's cells (what that costs: docs/planning.md).
/// The wire's limits lie far beyond: GridFrame's uint16 width and height,
/// the patch tiles' uint16 indices.
inline constexpr int kMaxMapCells = 2048;

/// The occupancy map (paper: 480 x 480 cells of 10 cm, 0.01 m² each).
struct MapConfig {
  /// 0: fit the scene: the paper's 480 x 480 cells when the scene fits in
  /// them (every procedural scene does), else the scene's own width and height
  /// (a 54 x 59 m floor plan gets a map of about 550 x 600 cells), up to
  /// kMaxMapCells a side. N > 0: a square of N x N cells; a larger scene is
  /// refused, or cropped when `crop` is set.
  int size_cells{0};
  double resolution_m{0.1};
  /// A floor plan larger than the map (N x N, or the paper's 480 x 480 when
  /// size_cells is 0) keeps its central part instead of being refused.
  bool crop{false};

  template <class V>
  void visit(V& v) {
    v.field("size_cells", size_cells,
            Check<int>{[](const int& n) { return n == 0 || (n >= 16 && n <= kMaxMapCells); },
                       "that is 0 (fit the scene) or in [16, " + std::to_string(kMaxMapCells) + "]"});
    v.field("resolution_m", resolution_m, in_range(0.01, 1.0));
    v.field("crop", crop);
  }
};

/// A TurtleBot-like robot and its discrete actions (paper section 5.1).
struct RobotConfig {
  double radius_m{0.18};
  double height_m{0.5};   ///< the camera sits on top (CameraConfig::mount_height_m)
  double forward_step_m{0.065};  ///< move_forward
  double turn_step_deg{12.5};    ///< turn_left / turn_right
  /// Gaussian actuation noise. The paper inherits iGibson's; these are comap's
  /// own values (about 15 % of a forward step, 1 degree per turn).
  bool actuation_noise{true};
  double forward_noise_std_m{0.01};
  double turn_noise_std_deg{1.0};

  template <class V>
  void visit(V& v) {
    v.field("radius_m", radius_m, in_range(0.05, 1.0));
    v.field("height_m", height_m, in_range(0.1, 2.0));
    v.field("forward_step_m", forward_step_m, in_range(0.001, 1.0));
    v.field("turn_step_deg", turn_step_deg, in_range(0.1, 180.0));
    v.field("actuation_noise", actuation_noise);
    v.field("forward_noise_std_m", forward_noise_std_m, in_range(0.0, 0.5));
    v.field("turn_noise_std_deg", turn_noise_std_deg, in_range(0.0, 45.0));
  }
};

/// The depth camera on each robot (authors' code: 90 deg HFOV, 96 x 96).
struct CameraConfig {
  int width{96};
  int height{96};
  double hfov_deg{90.0};
  double max_range_m{10.0};
  double mount_height_m{0.5};

  template <class V>
  void visit(V& v) {
    v.field("width", width, in_range(1, 4096));
    v.field("height", height, in_range(1, 4096));
    v.field("hfov_deg", hfov_deg, in_range(1.0, 179.0));
    v.field("max_range_m", max_range_m, in_range(0.1, 100.0));
    v.field("mount_height_m", mount_height_m, in_range(0.0, 3.0));
  }
};

/// The fleet simulator (comap's own; the paper used iGibson).
struct SimConfig {
  std::string renderer{"embree"};  ///< depth backend: embree (fast) or bullet (plain rayTest)
  double step_duration_s{0.25};    ///< simulated time per action (6.5 cm at a TurtleBot's 0.26 m/s)
  int physics_substeps{10};
  int threads{0};                  ///< rendering threads; 0 = every core
  /// How far depth rays are traced: "mapping", as far as the mapper reads
  /// (mapping.range_m, and no higher than the top of its obstacle band: the
  /// same map for less ray work), or "camera", to camera.max_range_m.
  std::string depth_reach{"mapping"};

  template <class V>
  void visit(V& v) {
    v.field("renderer", renderer, one_of({"embree", "bullet"}));
    v.field("step_duration_s", step_duration_s, in_range(0.01, 10.0));
    v.field("physics_substeps", physics_substeps, in_range(1, 1000));
    v.field("threads", threads, in_range(0, 256));
    v.field("depth_reach", depth_reach, one_of({"mapping", "camera"}));
  }
};

/// Depth -> occupancy and frontiers (paper section 5.1; offsets from the authors' code).
struct MappingConfig {
  double range_m{3.2};            ///< depth beyond this is discarded for mapping
  double floor_offset_m{0.05};    ///< points above floor + this may be obstacles
  double head_offset_m{0.08};     ///< ... and below the robot's head + this
  double frontier_clearance_m{0.2};  ///< frontier cells this close to obstacles are dropped
  double frontier_node_spacing_m{0.4};  ///< one frontier node per cell of this size
  int tile_size_cells{32};        ///< map update tiles on the wire

  template <class V>
  void visit(V& v) {
    v.field("range_m", range_m, in_range(0.1, 100.0));
    v.field("floor_offset_m", floor_offset_m, in_range(0.0, 1.0));
    v.field("head_offset_m", head_offset_m, in_range(0.0, 2.0));
    v.field("frontier_clearance_m", frontier_clearance_m, in_range(0.0, 2.0));
    v.field("frontier_node_spacing_m", frontier_node_spacing_m, in_range(0.1, 5.0));
    v.field("tile_size_cells", tile_size_cells, in_range(4, 256));
  }
};

/// Global and local planning (paper sections 4.3, 4.4 and 5.1).
struct PlanningConfig {
  int global_period_steps{25};       ///< a global plan every this many steps
  double controller_threshold_deg{12.5};  ///< λ_a: forward when |angle| < this
  bool obstacle_resistance{true};    ///< eq. 7 on the local planner's field
  double fmm_epsilon{0.001};         ///< ε of eq. 7
  double fmm_tau{4.0};               ///< τ of eq. 7
  double fmm_lambda_o{0.25};         ///< λ_o of eq. 7
  /// Plan again before the period ends when a robot arrives at its goal
  /// (comap's choice: the paper replans every 25 steps only, which leaves
  /// such a robot idle until then).
  bool replan_when_idle{true};
  /// A robot that gets no closer to its goal than it has been for this many
  /// steps gives it up: the goal's frontier is left out of every later plan
  /// and of the termination test; 0: never (comap's choice: some frontier
  /// cells border unknown pockets no camera can see, under low furniture or
  /// behind it, and the paper's criterion alone would then run every episode
  /// to the horizon). The paper's MDP: replan_when_idle false, this 0.
  int give_up_after_steps{40};
  /// The neural planner masks frontier nodes farther than this geodesic
  /// distance (authors' code); no classic planner reads it.
  double frontier_max_distance_m{10.0};
  /// The neural planner's model file; empty: the shipped one
  /// (models/neuralcomapping.pt, found beside the programs or in the source tree).
  std::string neural_model;
  /// The neural planner samples each robot's frontier from its policy (the
  /// authors evaluate so) instead of the linear assignment on its output.
  bool neural_sample{false};
  /// Whether a sampled goal may be a robot cell (a robot's own pooled cell,
  /// or a teammate's): the authors' action space, in training rollouts and
  /// with neural_sample alike. false: frontier nodes only, as the
  /// deterministic mode always chooses, so that training samples the MDP the
  /// deterministic policy is evaluated in.
  bool neural_sample_robot_cells{true};
  /// The sampling policy's temperature, the logits divided by it (1: the
  /// authors'), in training rollouts and with neural_sample alike; below 1
  /// the draws come closer to the deterministic mode's choices. The
  /// deterministic mode does not read it.
  double neural_sample_temperature{1.0};
  /// The ANS planners' model files, ans-cen's and ans-decen's; empty: the
  /// shipped one (models/ans-cen.pt, models/ans-decen.pt). They sample their
  /// goal with neural_sample too.
  std::string ans_model;
  std::string ans_decen_model;

  template <class V>
  void visit(V& v) {
    v.field("global_period_steps", global_period_steps, in_range(1, 10000));
    v.field("controller_threshold_deg", controller_threshold_deg, in_range(0.1, 180.0));
    v.field("obstacle_resistance", obstacle_resistance);
    v.field("fmm_epsilon", fmm_epsilon, greater_than(0.0));
    v.field("fmm_tau", fmm_tau, greater_than(0.0));
    v.field("fmm_lambda_o", fmm_lambda_o, greater_than(0.0));
    v.field("replan_when_idle", replan_when_idle);
    v.field("give_up_after_steps", give_up_after_steps, at_least(0));
    v.field("frontier_max_distance_m", frontier_max_distance_m, greater_than(0.0));
    v.field("neural_model", neural_model);
    v.field("neural_sample", neural_sample);
    v.field("neural_sample_robot_cells", neural_sample_robot_cells);
    v.field("neural_sample_temperature", neural_sample_temperature, greater_than(0.0));
    v.field("ans_model", ans_model);
    v.field("ans_decen_model", ans_decen_model);
  }
};

/// One exploration episode (paper section 5.1).
struct EpisodeConfig {
  int robots{3};
  double spawn_radius_m{3.0};       ///< λ_r: robots start within this geodesic distance
  int max_steps{5000};              ///< horizon
  int max_steps_large{10000};       ///< horizon for scenes larger than large_scene_m2
  double large_scene_m2{300.0};
  /// The reward of a decision, for the period since the one before:
  /// area_reward_per_m2 x the new explored m² + step_reward x the steps +
  /// cycle_reward. The defaults are the paper's text (-0.015 a step, λ_c
  /// 0.005); the authors' code gives 0.005 x (new m² - 4) a cycle, that is
  /// step_reward 0 and cycle_reward -0.02.
  double step_reward{-0.015};
  double area_reward_per_m2{0.005};  ///< λ_c
  double cycle_reward{0.0};

  /// The horizon on a scene of this explorable area (paper 5.1).
  int horizon_steps(double explorable_area_m2) const {
    return explorable_area_m2 > large_scene_m2 ? max_steps_large : max_steps;
  }

  template <class V>
  void visit(V& v) {
    v.field("robots", robots, in_range(1, 256));
    v.field("spawn_radius_m", spawn_radius_m, greater_than(0.0));
    v.field("max_steps", max_steps, at_least(1));
    v.field("max_steps_large", max_steps_large, at_least(1));
    v.field("large_scene_m2", large_scene_m2, greater_than(0.0));
    v.field("step_reward", step_reward);
    v.field("area_reward_per_m2", area_reward_per_m2);
    v.field("cycle_reward", cycle_reward);
  }
};

/// PPO, with the authors' numbers (NEURAL.md, "PPO").
struct TrainingConfig {
  double gamma{0.99};
  double gae_lambda{0.95};
  /// false (the authors'): gamma per decision. true: per planning period of
  /// the time each action lasted, gamma^(steps / planning.global_period_steps)
  /// a decision (training::gae): in comap's MDP, where an idle robot is
  /// replanned at once, a decision that comes sooner no longer discounts
  /// what follows sooner. The same in the paper's MDP (a decision every period).
  bool time_discount{false};
  double clip{0.2};               ///< of the ratio
  /// Of the value around its old estimate, in return units (0: unclipped).
  /// The authors' 0.2 is sized for their code's reward (about -0.02 a
  /// period); with the paper's text (-0.015 a step, -0.375 a period) returns
  /// are ~19x larger and the critic moves at most this much an update.
  double value_clip{0.2};
  int epochs{4};
  int minibatches{12};
  double value_coef{3.0};
  double entropy_coef{1e-4};
  double actor_lr{5e-4};
  double critic_lr{2.5e-5};
  double adam_eps{1e-5};
  double max_grad_norm{0.5};      ///< for the actor and the critic, each on its own
  /// The training scenes, comma-separated scene names (procedural NAME:SEED or
  /// a scene file); the default: 9 procedural scenes, 3 per Gibson-like bin,
  /// seeds no evaluation uses (evaluations take seeds 1, 2, ...).
  std::string scenes{"gibson-small:1001,gibson-small:1002,gibson-small:1003,gibson-middle:1001,gibson-middle:1002,"
                     "gibson-middle:1003,gibson-large:1001,gibson-large:1002,gibson-large:1003"};
  int environments{4};            ///< episodes side by side per update (one update per round of episodes)
  int max_steps{1500};            ///< a training episode's horizon (0: the paper's); cut ones bootstrap
  std::string critic{"light"};    ///< light (152k parameters) or authors (3.0M)
  /// What is trained: the NeuralCoMapping actor ("neural": actor_*, critic
  /// apply) or the ANS baseline's goal-regressing CNN, centralised
  /// ("ans-cen") or decentralised ("ans-decen"), its own value head for the
  /// critic (trained in process only, not by comap-trainer).
  std::string policy{"neural"};
  /// The actor: the method (learned, with history) or an ablation of the
  /// paper's Table 4: the affinity from the geodesic distance alone or from
  /// node correlation, or no history node sets; or comap's
  /// geodesic-residual (the geodesic affinity plus a gated learned one).
  std::string actor_affinity{"learned"};
  bool actor_history{true};
  int updates{1000};              ///< updates a run goes to (a resumed run too)
  int checkpoint_every{5};        ///< updates between checkpoints (and the last one)
  int torch_threads{0};           ///< libtorch's threads in the update; 0: one per core
  /// Imitation instead of PPO when set: a global planner's name (coscan, say)
  /// whose choices the actor learns to give (behaviour cloning, with DAgger's
  /// mixing below); the critic learns the returns of the policy that acted.
  std::string teacher;
  /// With a teacher: the share of decisions whose goals are the teacher's;
  /// the others are the actor's sample, labelled by the teacher all the same.
  double teacher_share{1.0};

  template <class V>
  void visit(V& v) {
    v.field("gamma", gamma, in_range(0.0, 1.0));
    v.field("gae_lambda", gae_lambda, in_range(0.0, 1.0));
    v.field("time_discount", time_discount);
    v.field("clip", clip, greater_than(0.0));
    v.field("value_clip", value_clip, at_least(0.0));
    v.field("epochs", epochs, in_range(1, 1000));
    v.field("minibatches", minibatches, in_range(1, 100000));
    v.field("value_coef", value_coef, at_least(0.0));
    v.field("entropy_coef", entropy_coef, at_least(0.0));
    v.field("actor_lr", actor_lr, greater_than(0.0));
    v.field("critic_lr", critic_lr, greater_than(0.0));
    v.field("adam_eps", adam_eps, greater_than(0.0));
    v.field("max_grad_norm", max_grad_norm, greater_than(0.0));
    v.field("scenes", scenes);
    v.field("environments", environments, in_range(1, 256));
    v.field("max_steps", max_steps, at_least(0));
    v.field("critic", critic, one_of({"light", "authors"}));
    v.field("policy", policy, one_of({"neural", "ans-cen", "ans-decen"}));
    v.field("actor_affinity", actor_affinity, one_of({"learned", "geodesic", "node-correlation", "geodesic-residual"}));
    v.field("actor_history", actor_history);
    v.field("updates", updates, at_least(0));
    v.field("checkpoint_every", checkpoint_every, at_least(1));
    v.field("torch_threads", torch_threads, in_range(0, 256));
    v.field("teacher", teacher);
    v.field("teacher_share", teacher_share, in_range(0.0, 1.0));
  }
};

struct LogConfig {
  std::string level{"info"};

  template <class V>
  void visit(V& v) {
    v.field("level", level, one_of({"trace", "debug", "info", "warn", "error", "off"}));
  }
};

/// Everything a run is configured by. Written beside every result.
struct Config {
  std::uint64_t seed{1};
  MapConfig map;
  RobotConfig robot;
  CameraConfig camera;
  SimConfig sim;
  MappingConfig mapping;
  PlanningConfig planning;
  EpisodeConfig episode;
  TrainingConfig training;
  LogConfig log;

  template <class V>
  void visit(V& v) {
    v.field("seed", seed);
    v.section("map", map);
    v.section("robot", robot);
    v.section("camera", camera);
    v.section("sim", sim);
    v.section("mapping", mapping);
    v.section("planning", planning);
    v.section("episode", episode);
    v.section("training", training);
    v.section("log", log);
  }
};

/// Reads a YAML file over the defaults: keys it names replace the default,
/// keys it omits keep it. Throws comap::Exception with one line naming the
/// file, the key, the value and what was expected, for an unreadable file,
/// an unknown key, a wrong type or an out-of-range value.
Config load_config(const std::string& path);

/// The same, from YAML text; `source` names it in messages.
Config parse_config(const std::string& yaml_text, const std::string& source = "<string>");

/// Applies the YAML text over an existing config.
void merge_config(Config& config, const std::string& yaml_text, const std::string& source);

/// Applies one `section.key=value` override (from a command line), with the
/// same checks and messages as a file.
void apply_override(Config& config, const std::string& assignment);

/// Why `text` is not a seed, or "" when it is one. A seed is written in
/// decimal digits only: a whole number in [0, 2^64 - 1]; a sign, a fraction,
/// hex or a value beyond 64 bits is refused (strtoull would wrap "-5").
std::string seed_problem(const std::string& text);

/// The seed `text` stands for. Throws comap::Exception "<what>: expected a
/// seed ..., got '<text>'" where seed_problem() finds one; `what` names the
/// input, e.g. "--seed" or "scene 'gibson-small:x'".
std::uint64_t parse_seed(const std::string& text, const std::string& what);

/// The effective config as YAML (round-trips through parse_config).
std::string to_yaml(const Config& config);

}  // namespace comap
