#include "comap/neural/planner.hpp"

#include <torch/torch.h>

#include <cmath>
#include <limits>
#include <mutex>
#include <string>

#include "comap/core/paths.hpp"
#include "comap/core/result.hpp"
#include "comap/neural/ans.hpp"
#include "comap/neural/model_file.hpp"
#include "comap/neural/policy.hpp"
#include "comap/neural/threads.hpp"

namespace comap::neural {

namespace {

Cell cell_of(const planning::ObservationNode& node) { return {node.cell.y, node.cell.x}; }

std::vector<Cell> cells_of(const std::vector<planning::ObservationNode>& nodes) {
  std::vector<Cell> out;
  out.reserve(nodes.size());
  for (const auto& n : nodes) out.push_back(cell_of(n));
  return out;
}

/// The sampling generator of one input: its episode's seed and cycle, so that
/// a plan depends on nothing else (GlobalPlanner's contract).
at::Generator generator_for(const planning::PlanningInput& in) {
  const std::uint64_t mixed = in.seed * 0x9E3779B97F4A7C15ULL + static_cast<std::uint64_t>(in.cycle) * 0xBF58476D1CE4E5B9ULL;
  return make_generator(mixed ^ 0x6E657572616CULL);  // "neural"
}

}  // namespace

Graph graph_of(const planning::Observation& ob) {
  Graph g;
  g.robots = cells_of(ob.robot_nodes);
  g.frontiers = cells_of(ob.frontier_nodes);
  g.history_robots = cells_of(ob.history_robot_nodes);
  g.history_goals = cells_of(ob.history_goal_nodes);
  g.distance = ob.distances;
  g.outside_window = ob.outside_window;
  return g;
}

planning::Assignment assignment_of(const planning::PlanningInput& in, const planning::Observation& ob,
                                   const std::vector<int>& choice) {
  if (choice.size() != in.robots.size())
    throw Exception(ErrorCode::kInvalidArgument, "neural planner: " + std::to_string(choice.size()) + " choices for " +
                                                     std::to_string(in.robots.size()) + " robots");
  planning::Assignment a;
  for (std::size_t r = 0; r < in.robots.size(); ++r) {
    bool reachable = false;
    for (std::size_t n = 0; n < in.frontiers.nodes.size() && !reachable; ++n) reachable = std::isfinite(in.distance(r, n));
    const int f = choice[r];
    if (!reachable || f < 0 || f >= static_cast<int>(ob.frontier_count())) {
      a.goals.push_back(std::nullopt);
      a.nodes.push_back(-1);
      a.reasons.push_back(in.frontiers.nodes.empty() ? "no frontier" : "no reachable frontier");
      continue;
    }
    const int node = ob.frontier_nodes[static_cast<std::size_t>(f)].frontier;
    a.nodes.push_back(node);
    a.goals.push_back(node >= 0 ? in.frontiers.nodes[static_cast<std::size_t>(node)].position
                                : ob.goal_of(in.static_map.geometry(), ob.frontier_nodes[static_cast<std::size_t>(f)].cell));
    a.reasons.emplace_back();
  }
  return a;
}

std::vector<int> choice_of(const planning::Observation& ob, const planning::Assignment& assignment) {
  const std::size_t R = ob.robot_count(), F = ob.frontier_count();
  if (assignment.goals.size() != R)
    throw Exception(ErrorCode::kInvalidArgument, "choice_of: an assignment of " + std::to_string(assignment.goals.size()) +
                                                     " goals for " + std::to_string(R) + " robots");
  std::vector<int> choice(R, -1);
  for (std::size_t r = 0; r < R; ++r) {
    if (!assignment.goals[r]) continue;
    const comap::Cell goal = ob.pooled.world_to_cell(*assignment.goals[r]);
    long best = std::numeric_limits<long>::max();
    for (std::size_t f = 0; f < F; ++f) {
      const std::size_t rf = r * F + f;
      if (ob.frontier_nodes[f].frontier < 0 || ob.unreachable[rf] || ob.outside_window[rf]) continue;
      const long dx = ob.frontier_nodes[f].cell.x - goal.x, dy = ob.frontier_nodes[f].cell.y - goal.y;
      if (dx * dx + dy * dy < best) best = dx * dx + dy * dy, choice[r] = static_cast<int>(f);
    }
  }
  return choice;
}

std::filesystem::path default_model_file() {
  const std::string relative = "models/neuralcomapping.pt";
  const std::filesystem::path in_sources = COMAP_SOURCE_MODELS_DIR "/neuralcomapping.pt";
  if (auto found = find_shared_file(relative, in_sources); !found.empty()) return found;
  std::string looked;
  for (const auto& p : shared_file_places(relative, in_sources)) looked += (looked.empty() ? "" : ", ") + p.string();
  throw Exception(ErrorCode::kNotFound, "neural planner: no model file (looked at " + looked +
                                            "): name one with --set planning.neural_model=FILE, or train one with comap train");
}

namespace {

NeuralPlannerOptions with_model_file(NeuralPlannerOptions o) {
  if (o.model.empty()) o.model = default_model_file();
  return o;
}

}  // namespace

NeuralPlannerOptions NeuralPlannerOptions::from(const Config& c) {
  NeuralPlannerOptions o;
  o.model = c.planning.neural_model;
  o.sample = c.planning.neural_sample;
  o.sample_robot_cells = c.planning.neural_sample_robot_cells;
  o.sample_temperature = c.planning.neural_sample_temperature;
  o.observation = planning::ObservationOptions::from(c);
  return o;
}

NeuralPlanner::NeuralPlanner(NeuralPlannerOptions options)
    : options_(with_model_file(std::move(options))),
      actor_(read_actor(options_.model)) {  // the method or an ablation, as the file says
  actor_->eval();
}

NeuralPlanner::NeuralPlanner(Actor actor, NeuralPlannerOptions options)
    : options_(std::move(options)), actor_(std::move(actor)) {
  if (!actor_) throw Exception(ErrorCode::kInvalidArgument, "neural planner: no actor");
}

Actor NeuralPlanner::actor() const {
  std::lock_guard lock(mutex_);
  return actor_;
}

std::string NeuralPlanner::architecture() const { return actor()->config().architecture(); }

std::uint32_t NeuralPlanner::policy_version() const {
  std::lock_guard lock(mutex_);
  return version_;
}

void NeuralPlanner::use_policy(const std::vector<std::uint8_t>& model_file, std::uint32_t version,
                               const std::string& what) {
  Actor fresh(actor()->config());
  load_actor(fresh, model_file, what);  // throws with `what` named; nothing changed yet
  fresh->eval();
  std::lock_guard lock(mutex_);
  actor_ = std::move(fresh);  // plans under way keep the handle they took
  version_ = version;
}

planning::Assignment NeuralPlanner::plan(const planning::PlanningInput& input) const { return plan_all({&input}).front(); }

std::vector<planning::Assignment> NeuralPlanner::plan_all(const std::vector<const planning::PlanningInput*>& inputs) const {
  std::vector<planning::Assignment> out(inputs.size());
  std::vector<planning::Observation> observations;
  std::vector<Graph> graphs;
  std::vector<std::size_t> planned;  // inputs with robots and frontier nodes
  for (std::size_t i = 0; i < inputs.size(); ++i) {
    const planning::PlanningInput& in = *inputs[i];
    if (in.robots.empty() || in.frontiers.nodes.empty()) {
      out[i] = assignment_of(in, planning::Observation{}, std::vector<int>(in.robots.size(), -1));
      continue;
    }
    observations.push_back(planning::make_observation(in, {}, options_.observation));
    graphs.push_back(graph_of(observations.back()));
    planned.push_back(i);
  }
  if (graphs.empty()) return out;

  c10::InferenceMode inference;
  const GraphBatch batch = make_batch(graphs);
  const torch::Tensor logits = actor()->forward(batch).logits;
  std::vector<std::vector<int>> choices;
  if (options_.sample) {
    const torch::Tensor drawn_from =
        sampling_logits(logits, batch, options_.sample_robot_cells, options_.sample_temperature);
    for (std::size_t k = 0; k < planned.size(); ++k) {
      at::Generator gen = generator_for(*inputs[planned[k]]);
      // Only this graph's rows and columns: the draws must not depend on the
      // padding the other graphs of the batch bring (torch draws one number per column).
      const auto b = static_cast<int64_t>(k);
      const int64_t R = graphs[k].robot_count(), F = graphs[k].frontier_count();
      const auto drawn = sample(drawn_from.slice(0, b, b + 1).slice(1, 0, R).slice(2, 0, F),
                                batch.robot_mask.slice(0, b, b + 1).slice(1, 0, R), gen);
      const auto a = drawn.accessor<int64_t, 2>();
      choices.emplace_back();
      for (int r = 0; r < graphs[k].robot_count(); ++r) choices.back().push_back(static_cast<int>(a[0][r]));
    }
  } else {
    // A deterministic policy that sends robots to robot cells is stuck for
    // good: a robot told to stay stays, robots sent to each other's cells meet
    // and stand, the input stays and so does the choice (seen: three robots
    // frozen from step 1100 to the horizon at 77 % coverage). Robot cells
    // remain nodes of the graph (the network sees them), but in this mode only
    // frontier nodes are goals, and never the one in the robot's own cell.
    GraphBatch held = batch;
    held.unreachable = batch.unreachable.clone();
    torch::Tensor scores = logits.clone();
    auto blocked = held.unreachable.accessor<bool, 3>();
    auto score = scores.accessor<float, 3>();
    for (std::size_t k = 0; k < graphs.size(); ++k) {
      const auto b = static_cast<int64_t>(k);
      const Graph& g = graphs[k];
      for (int r = 0; r < g.robot_count(); ++r)
        for (int f = 0; f < g.frontier_count(); ++f) {
          const bool robot_cell = observations[k].frontier_nodes[static_cast<std::size_t>(f)].frontier < 0;
          const bool own_cell = g.frontiers[f].row == g.robots[r].row && g.frontiers[f].col == g.robots[r].col;
          if (!robot_cell && !own_cell) continue;
          blocked[b][r][f] = true;  // out of the assignment
          score[b][r][f] = -std::numeric_limits<float>::infinity();  // and last for a robot left out of it
        }
    }
    choices = choose_deterministic(scores, held);
  }
  for (std::size_t k = 0; k < planned.size(); ++k)
    out[planned[k]] = assignment_of(*inputs[planned[k]], observations[k], choices[k]);
  return out;
}

void register_neural_planner() {
  static std::once_flag once;
  std::call_once(once, [] {
    planning::register_global_planner("neural", planning::PlannerTraits{false, true, false}, [](const Config& c) {
      // A plan is small work and the programs that build planners by name run
      // several episodes or services side by side: one thread each, for
      // libtorch and OpenBLAS alike (threads.hpp).
      use_threads(1);
      return std::make_unique<NeuralPlanner>(NeuralPlannerOptions::from(c));
    });
    for (const AnsSetting setting : {AnsSetting::kCentralised, AnsSetting::kDecentralised})
      planning::register_global_planner(ans_planner_name(setting), planning::PlannerTraits{false, true, false},
                                        [setting](const Config& c) {
                                          use_threads(1);
                                          return std::make_unique<AnsPlanner>(c, setting);
                                        });
  });
}

std::shared_ptr<PolicyPlanner> make_policy_planner(const Config& config) {
  use_threads(1);  // as the registry's factory
  return std::make_shared<NeuralPlanner>(NeuralPlannerOptions::from(config));
}

}  // namespace comap::neural
