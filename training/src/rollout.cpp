#include "comap/training/rollout.hpp"

#include <algorithm>
#include <chrono>

#include "comap/core/rng.hpp"
#include "comap/neural/planner.hpp"
#include "comap/neural/policy.hpp"
#include "comap/sim/scene_source.hpp"
#include "comap/training/trainer.hpp"

namespace comap::training {

namespace {
using Clock = std::chrono::steady_clock;
double seconds_since(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }
}  // namespace

std::uint64_t stream_seed(std::uint64_t seed, int update, Stream stream) {
  return Rng(seed).fork(static_cast<std::uint64_t>(update) * 16 + static_cast<std::uint64_t>(stream)).next_u64();
}

std::vector<EpisodeTask> round_tasks(const Config& config, int update) {
  const auto scenes = training_scenes(config.training);
  const auto K = static_cast<std::size_t>(config.training.environments);
  Rng episode_rng(stream_seed(config.seed, update, Stream::kEpisodes));
  const Rng action_rng(stream_seed(config.seed, update, Stream::kActions));
  std::vector<EpisodeTask> tasks(K);
  for (std::size_t k = 0; k < K; ++k) {
    tasks[k].slot = static_cast<int>(k);
    tasks[k].scene = scenes[(static_cast<std::size_t>(update) * K + k) % scenes.size()];
    tasks[k].seed = episode_rng.next_u64() >> 1;
    tasks[k].action_seed = action_rng.fork(k).next_u64();
  }
  return tasks;
}

torch::Tensor policy_logits(const torch::Tensor& logits, const neural::GraphBatch& batch, const Config& config) {
  return neural::sampling_logits(logits, batch, config.planning.neural_sample_robot_cells,
                                 config.planning.neural_sample_temperature);
}

torch::Tensor critic_channels(const planning::Observation& ob) {
  const int w = ob.pooled.width, h = ob.pooled.height;
  const GridMap<float>* grids[neural::kCriticChannels] = {&ob.obstacle, &ob.frontier, &ob.robots,
                                                           &ob.trajectory, &ob.explored, &ob.explorable};
  torch::Tensor full = torch::empty({neural::kCriticChannels, h, w});
  for (int c = 0; c < neural::kCriticChannels; ++c)
    std::copy(grids[c]->data().begin(), grids[c]->data().end(), full[c].data_ptr<float>());
  constexpr int S = neural::kPooledSize;
  if (w > S || h > S) full = std::get<0>(torch::adaptive_max_pool2d(full.unsqueeze(0), {S, S})).squeeze(0);
  torch::Tensor out = torch::zeros({neural::kCriticChannels, S, S});
  const int64_t hh = std::min<int64_t>(full.size(1), S), ww = std::min<int64_t>(full.size(2), S);
  out.slice(1, 0, hh).slice(2, 0, ww).copy_(full.slice(1, 0, hh).slice(2, 0, ww));
  return out;
}

const Scene& RoundEpisodes::scene(const std::string& spec) {
  auto it = scenes_.find(spec);
  if (it == scenes_.end()) it = scenes_.emplace(spec, sim::resolve_scene(spec, config_).build()).first;
  return it->second;
}

episode::Environments& RoundEpisodes::reset(
    const std::vector<EpisodeTask>& tasks, const std::function<std::shared_ptr<const planning::GlobalPlanner>()>& policy) {
  const std::size_t K = tasks.size();
  if (!environments_ || environments_->size() != K) {
    episode::EpisodeOptions eo;
    eo.config = config_;
    eo.planner = policy();
    eo.max_steps = config_.training.max_steps;
    std::vector<std::uint64_t> seeds;
    for (const auto& t : tasks) seeds.push_back(t.seed);
    environments_ = std::make_unique<episode::Environments>(scene(tasks.front().scene), eo, seeds);
  }
  episode::Environments& envs = *environments_;
  for (std::size_t k = 0; k < K; ++k) {
    const Scene& s = scene(tasks[k].scene);
    if (envs[k].scene().name == s.name) envs[k].reset(tasks[k].seed);
    else envs[k].reset(s, tasks[k].seed);
  }
  return envs;
}

planning::PlanningInput final_input(const episode::Episode& episode, const Config& c) {
  std::vector<planning::RobotInput> robots;
  for (const RobotId& id : episode.sim().robot_ids()) robots.push_back({id, episode.sim().robot(id)->pose});
  planning::PrepareOptions prep;
  prep.robot_radius_m = c.robot.radius_m;
  prep.mapping = c.mapping;
  return planning::prepare_planning_input(episode.map(), std::move(robots), prep);
}

std::vector<planning::PlanningInput> final_robot_inputs(const episode::Episode& episode, const Config& c) {
  planning::PrepareOptions prep;
  prep.robot_radius_m = c.robot.radius_m;
  prep.mapping = c.mapping;
  std::vector<planning::PlanningInput> inputs;
  for (const RobotId& id : episode.sim().robot_ids())
    if (const OccupancyMap* own = episode.own_map(id))
      inputs.push_back(planning::prepare_planning_input(*own, {{id, episode.sim().robot(id)->pose}}, prep));
  return inputs;
}

RolloutWorker::RolloutWorker(Config config) : config_(std::move(config)), episodes_(config_) {
  if (!config_.training.teacher.empty()) teacher_ = planning::make_global_planner(config_.training.teacher, config_);
}
RolloutWorker::~RolloutWorker() = default;

float period_of(const episode::Decision& d, const Config& config) {
  return static_cast<float>(d.steps) / static_cast<float>(config.planning.global_period_steps);
}

Rollout RolloutWorker::collect(neural::Actor actor, const std::vector<EpisodeTask>& tasks,
                               const std::function<bool()>& cancelled) {
  const Config& c = config_;
  const std::size_t K = tasks.size();
  Rollout rollout;
  if (K == 0) return rollout;
  // Never asked to plan (the worker answers every decision itself), the
  // policy tells the episodes how far its observation reads the distance
  // fields, so that they are marched no farther.
  episode::Environments& envs = episodes_.reset(tasks, [&] {
    return std::make_shared<neural::NeuralPlanner>(actor, neural::NeuralPlannerOptions::from(c));
  });
  std::vector<at::Generator> generators;
  std::vector<Rng> teacher_draws;  // which decisions the teacher acts on
  for (std::size_t k = 0; k < K; ++k) {
    generators.push_back(neural::make_generator(tasks[k].action_seed));
    teacher_draws.emplace_back(Rng(tasks[k].action_seed).fork(1));
  }
  const planning::ObservationOptions obs_options = planning::ObservationOptions::from(c);

  rollout.traces.resize(K);
  for (std::size_t k = 0; k < K; ++k) rollout.traces[k].slot = tasks[k].slot;
  std::vector<bool> finished(K, false);
  torch::NoGradGuard no_grad;
  while (std::find(finished.begin(), finished.end(), false) != finished.end()) {
    if (cancelled && cancelled()) return {};
    const auto decisions = envs.step_until_decisions();
    for (std::size_t k = 0; k < K; ++k) {
      if (finished[k]) continue;
      const episode::Decision& d = *decisions[k];
      Trace& trace = rollout.traces[k];
      if (trace.samples.size() > trace.rewards.size()) {
        trace.rewards.push_back(static_cast<float>(d.reward));
        trace.periods.push_back(period_of(d, c));
      }
      if (d.done()) {
        finished[k] = true;
        trace.terminated = d.terminated;
        const episode::EpisodeResult result = envs[k].result();
        trace.steps = result.steps;
        trace.reward = result.reward;
        trace.coverage_pct = result.coverage_pct;
        if (!d.terminated && !trace.samples.empty()) {
          // Cut by the horizon: the return goes on, estimated by the critic from where the episode stopped.
          const auto input = final_input(envs[k], c);
          const auto ob = planning::make_observation(input, {envs[k].trajectory(), &envs[k].scene().explorable},
                                                     obs_options);
          trace.bootstrap_channels = critic_channels(ob).to(torch::kUInt8);
        }
        continue;
      }
      const auto t_observe = Clock::now();
      const auto observation =
          planning::make_observation(*d.input, {envs[k].trajectory(), &envs[k].scene().explorable}, obs_options);
      Sample s;
      s.graph = neural::graph_of(observation);
      s.channels = critic_channels(observation).to(torch::kUInt8);
      rollout.observe_s += seconds_since(t_observe);
      // One graph a forward pass: padding it into a batch with the other
      // episodes' would make its logits depend on theirs in the last bits.
      const auto t_forward = Clock::now();
      const neural::GraphBatch batch = neural::make_batch({s.graph});
      const torch::Tensor logits = policy_logits(actor->forward(batch).logits, batch, c);
      torch::Tensor actions = neural::sample(logits, batch.robot_mask, generators[k]);
      rollout.forward_s += seconds_since(t_forward);
      const auto aa = actions.accessor<int64_t, 2>();
      for (int r = 0; r < s.graph.robot_count(); ++r) s.actions.push_back(static_cast<int>(aa[0][r]));
      auto assignment = neural::assignment_of(*d.input, observation, s.actions);
      if (teacher_) {
        planning::Assignment taught = teacher_->plan(*d.input);
        s.teacher_actions = neural::choice_of(observation, taught);
        if (teacher_draws[k].bernoulli(c.training.teacher_share)) {
          // The teacher acts: its own goals, and the actions recorded are the
          // nodes they map to (the actor's sample where none does).
          for (std::size_t r = 0; r < s.actions.size(); ++r)
            if (s.teacher_actions[r] >= 0) {
              s.actions[r] = s.teacher_actions[r];
              actions[0][static_cast<int64_t>(r)] = s.teacher_actions[r];
            }
          assignment = std::move(taught);
        }
      }
      s.log_prob = neural::log_prob(logits, actions, batch.robot_mask)[0].item<float>();
      trace.samples.push_back(std::move(s));
      envs[k].apply(assignment).value();
    }
  }
  return rollout;
}

}  // namespace comap::training
