#include "comap/training/ans_trainer.hpp"

#include <algorithm>
#include <chrono>
#include <map>
#include <thread>

#include "comap/core/result.hpp"
#include "comap/core/rng.hpp"
#include "comap/neural/archive.hpp"
#include "comap/neural/policy.hpp"
#include "comap/neural/threads.hpp"
#include "comap/planning/observation.hpp"
#include "comap/sim/scene_source.hpp"
#include "comap/training/ppo.hpp"

namespace comap::training {

namespace {

using Clock = std::chrono::steady_clock;
double seconds_since(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }

constexpr const char* kCheckpointFormat = "comap.training.ans-checkpoint";
constexpr std::int64_t kCheckpointVersion = 1;

std::string checkpoint_name(const std::filesystem::path& f) { return "ANS checkpoint '" + f.string() + "'"; }

/// Robot inputs of several samples as one batch, and which sample each robot is of.
struct RobotBatch {
  torch::Tensor maps, headings, actions;
  torch::Tensor owner;  ///< [N] int64: the sample's index in the list
  torch::Tensor robots; ///< [B] float: robots per sample
};

RobotBatch batch_of(const std::vector<const AnsSample*>& samples, bool with_actions) {
  std::vector<torch::Tensor> maps, headings, actions, owner;
  RobotBatch b;
  b.robots = torch::empty({static_cast<int64_t>(samples.size())});
  for (std::size_t i = 0; i < samples.size(); ++i) {
    const int64_t R = samples[i]->maps.size(0);
    maps.push_back(samples[i]->maps);
    headings.push_back(samples[i]->headings);
    if (with_actions) actions.push_back(samples[i]->actions);
    owner.push_back(torch::full({R}, static_cast<int64_t>(i), torch::kInt64));
    b.robots[static_cast<int64_t>(i)] = static_cast<float>(R);
  }
  b.maps = torch::cat(maps);
  b.headings = torch::cat(headings);
  if (with_actions) b.actions = torch::cat(actions);
  b.owner = torch::cat(owner);
  return b;
}

/// The observations of the robots a decision plans for, one part per input
/// (the fleet's, or each due robot's on its own map), stacked.
struct DecisionObservation {
  std::vector<neural::AnsObservation> parts;
  torch::Tensor maps, headings;
};

DecisionObservation observe(const std::vector<const planning::PlanningInput*>& inputs, double dilation) {
  DecisionObservation ob;
  std::vector<torch::Tensor> maps, headings;
  for (const auto* in : inputs) {
    ob.parts.push_back(neural::ans_observation(*in, dilation));
    maps.push_back(ob.parts.back().maps);
    headings.push_back(ob.parts.back().headings);
  }
  ob.maps = torch::cat(maps);
  ob.headings = torch::cat(headings);
  return ob;
}

/// The goals of actions [R, 2] (R the robots of every part, in order).
planning::Assignment assignment_of(const std::vector<const planning::PlanningInput*>& inputs,
                                   const DecisionObservation& ob, const torch::Tensor& actions) {
  std::vector<planning::Assignment> plans;
  int64_t at = 0;
  for (std::size_t j = 0; j < inputs.size(); ++j) {
    const int64_t R = ob.parts[j].maps.size(0);
    plans.push_back(neural::ans_assignment(*inputs[j], ob.parts[j], actions.slice(0, at, at + R)));
    at += R;
  }
  return episode::joined(plans);
}

/// Per sample, the sum of a per-robot quantity over its robots.
torch::Tensor per_sample(const torch::Tensor& per_robot, const RobotBatch& b) {
  return torch::zeros({b.robots.size(0)}, per_robot.options()).index_add(0, b.owner, per_robot);
}

}  // namespace

AnsTrainer::AnsTrainer(TrainerOptions options) : TrainingRun(std::move(options)), episodes_(options_.config) {
  const Config& c = options_.config;
  if (c.training.policy != "ans-cen" && c.training.policy != "ans-decen")
    throw Exception(ErrorCode::kInvalidArgument,
                    "AnsTrainer trains training.policy ans-cen or ans-decen, not '" + c.training.policy + "'");
  setting_ = c.training.policy == "ans-decen" ? neural::AnsSetting::kDecentralised : neural::AnsSetting::kCentralised;
  if (!c.training.teacher.empty())
    throw Exception(ErrorCode::kInvalidArgument, "training.teacher '" + c.training.teacher +
                                                     "': the ANS baseline is trained by PPO only; leave training.teacher empty");
  neural::use_threads(c.training.torch_threads > 0 ? c.training.torch_threads
                                                  : static_cast<int>(std::max(1U, std::thread::hardware_concurrency())));
  for (const auto& spec : training_scenes(c.training)) (void)sim::resolve_scene(spec, c);
  torch::manual_seed(c.seed);
  network_ = neural::AnsNetwork();
  if (!options_.warm_start.empty()) {
    if (is_checkpoint(options_.warm_start, kCheckpointFormat)) load_checkpoint(options_.warm_start, /*weights_only=*/true);
    else network_ = neural::read_ans_network(options_.warm_start);
    network_->train();
  }
  const auto& t = c.training;
  actor_optimizer_ = std::make_unique<torch::optim::Adam>(network_->actor_parameters(),
                                                           torch::optim::AdamOptions(t.actor_lr).eps(t.adam_eps));
  critic_optimizer_ = std::make_unique<torch::optim::Adam>(network_->critic_parameters(),
                                                          torch::optim::AdamOptions(t.critic_lr).eps(t.adam_eps));
}

AnsTrainer::~AnsTrainer() = default;

std::unique_ptr<AnsTrainer> AnsTrainer::start(TrainerOptions options) {
  claim_run_dir(options.run_dir);
  std::unique_ptr<AnsTrainer> t(new AnsTrainer(std::move(options)));
  t->write_new_run_files();
  return t;
}

std::unique_ptr<AnsTrainer> AnsTrainer::resume(TrainerOptions options) {
  options.warm_start.clear();
  std::unique_ptr<AnsTrainer> t(new AnsTrainer(std::move(options)));
  t->load_checkpoint(t->options_.run_dir / "checkpoint.pt");
  t->reopen_run_files();
  return t;
}

std::vector<AnsTrace> AnsTrainer::collect(int u, double& forward_s, double& observe_s) {
  const Config& c = options_.config;
  const auto tasks = round_tasks(c, u);
  const std::size_t K = tasks.size();
  std::vector<AnsTrace> traces(K);
  if (K == 0) return traces;
  episode::Environments& envs =
      episodes_.reset(tasks, [&] { return std::make_shared<neural::AnsPlanner>(network_, c, setting_); });
  std::vector<at::Generator> generators;
  for (const auto& task : tasks) generators.push_back(neural::make_generator(task.action_seed));
  const double dilation = planning::ObservationOptions::from(c).obstacle_dilation_m;
  // Each episode's robot positions at their decisions so far: a cut
  // episode's last input has its history as the planner's inputs had theirs.
  std::vector<std::map<RobotId, std::vector<Point2>>> history(K);
  std::vector<bool> finished(K, false);
  torch::NoGradGuard no_grad;
  while (std::find(finished.begin(), finished.end(), false) != finished.end()) {
    const auto decisions = envs.step_until_decisions();
    std::vector<std::size_t> acting;
    std::vector<DecisionObservation> observations;
    const auto t_observe = Clock::now();
    for (std::size_t k = 0; k < K; ++k) {
      if (finished[k]) continue;
      const episode::Decision& d = *decisions[k];
      AnsTrace& trace = traces[k];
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
          std::vector<planning::PlanningInput> last =
              setting_ == neural::AnsSetting::kDecentralised ? final_robot_inputs(envs[k], c)
                                                             : std::vector<planning::PlanningInput>{final_input(envs[k], c)};
          std::vector<const planning::PlanningInput*> inputs;
          for (auto& in : last) {
            for (std::size_t r = 0; r < in.robots.size(); ++r) in.past_positions[r] = history[k][in.robots[r].id];
            inputs.push_back(&in);
          }
          const DecisionObservation ob = observe(inputs, dilation);
          trace.bootstrap.maps = ob.maps;
          trace.bootstrap.headings = ob.headings;
        }
        continue;
      }
      observations.push_back(observe(d.inputs(), dilation));
      for (const auto* in : d.inputs())
        for (std::size_t r = 0; r < in->robots.size(); ++r) {
          std::vector<Point2>& seen = history[k][in->robots[r].id];
          seen = in->past_positions[r];
          seen.push_back(in->robots[r].pose.translation());
        }
      acting.push_back(k);
    }
    observe_s += seconds_since(t_observe);
    if (acting.empty()) continue;
    // One forward pass for every episode at a decision; each draws from its own generator.
    const auto t_forward = Clock::now();
    std::vector<torch::Tensor> maps, headings;
    for (const auto& ob : observations) maps.push_back(ob.maps), headings.push_back(ob.headings);
    const neural::AnsOutput out = network_->forward(torch::cat(maps), torch::cat(headings));
    int64_t at = 0;
    std::vector<planning::Assignment> assignments;
    for (std::size_t j = 0; j < acting.size(); ++j) {
      const std::size_t k = acting[j];
      const int64_t R = observations[j].maps.size(0);
      const neural::AnsOutput mine{out.mean.slice(0, at, at + R), out.std, out.value.slice(0, at, at + R)};
      at += R;
      AnsSample s;
      s.maps = observations[j].maps;
      s.headings = observations[j].headings;
      s.actions = neural::gaussian_sample(mine, generators[k]);
      s.log_prob = neural::gaussian_log_prob(mine, s.actions).sum().item<float>();
      assignments.push_back(assignment_of(decisions[k]->inputs(), observations[j], s.actions));
      traces[k].samples.push_back(std::move(s));
    }
    forward_s += seconds_since(t_forward);
    for (std::size_t j = 0; j < acting.size(); ++j) envs[acting[j]].apply(assignments[j]).value();
  }
  return traces;
}

std::vector<float> AnsTrainer::values_of(const std::vector<const AnsSample*>& samples) {
  constexpr std::size_t kChunk = 16;
  torch::NoGradGuard no_grad;
  std::vector<float> out;
  out.reserve(samples.size());
  for (std::size_t at = 0; at < samples.size(); at += kChunk) {
    const std::vector<const AnsSample*> chunk(samples.begin() + static_cast<std::ptrdiff_t>(at),
                                              samples.begin() + static_cast<std::ptrdiff_t>(std::min(samples.size(), at + kChunk)));
    const RobotBatch b = batch_of(chunk, false);
    const torch::Tensor v = (per_sample(network_->forward(b.maps, b.headings).value, b) / b.robots).contiguous();
    out.insert(out.end(), v.data_ptr<float>(), v.data_ptr<float>() + v.numel());
  }
  return out;
}

void AnsTrainer::learn(std::vector<AnsTrace>& traces, int u, UpdateRecord& record) {
  const TrainingConfig& t = options_.config.training;
  std::vector<const AnsSample*> estimated;
  for (const auto& trace : traces) {
    for (const auto& s : trace.samples) estimated.push_back(&s);
    if (trace.bootstrap.maps.defined()) estimated.push_back(&trace.bootstrap);
  }
  std::vector<EpisodeReturns> episodes;
  std::vector<const AnsSample*> samples;
  for (auto& trace : traces) {
    EpisodeReturns e{&trace.rewards, t.time_discount ? &trace.periods : nullptr, {}, trace.bootstrap.maps.defined(),
                     trace.terminated};
    for (const auto& s : trace.samples) e.log_probs.push_back(s.log_prob), samples.push_back(&s);
    episodes.push_back(std::move(e));
  }
  const RoundTargets targets = round_targets(episodes, values_of(estimated), t);
  const int64_t n = targets.size();
  record.decisions = static_cast<int>(n);
  if (n == 0) return;
  record.explained_variance = targets.explained_variance;

  const auto loss_of = [&](const std::vector<std::int64_t>& mb) {
    std::vector<const AnsSample*> chosen;
    for (const auto i : mb) chosen.push_back(samples[static_cast<std::size_t>(i)]);
    const RobotBatch b = batch_of(chosen, true);
    const neural::AnsOutput out = network_->forward(b.maps, b.headings);
    const torch::Tensor index = torch::tensor(mb);
    Minibatch m;
    m.log_prob = per_sample(neural::gaussian_log_prob(out, b.actions), b);
    m.entropy = per_sample(neural::gaussian_entropy(out), b);
    m.old_log_prob = targets.old_log_probs.index_select(0, index);
    m.value = per_sample(out.value, b) / b.robots;
    m.old_value = targets.old_values.index_select(0, index);
    m.returns = targets.returns.index_select(0, index);
    m.advantages = targets.advantages.index_select(0, index);
    return ppo_loss(m, t);
  };
  std::vector<std::size_t> per_episode;
  for (const auto& trace : traces) per_episode.push_back(trace.samples.size());
  record.gradient_cosine = gradient_cosine(
      per_episode, static_cast<std::size_t>(n / t.minibatches),
      [&](const std::vector<std::int64_t>& part) { return loss_of(part).total; }, network_->actor_parameters());

  Rng rng(stream_seed(options_.config.seed, u, Stream::kMinibatches));
  int steps = 0;
  for (int epoch = 0; epoch < t.epochs; ++epoch) {
    for (const auto& mb : minibatches(n, t.minibatches, rng)) {
      const PpoLoss loss = loss_of(mb);
      actor_optimizer_->zero_grad();
      critic_optimizer_->zero_grad();
      loss.total.backward();
      torch::nn::utils::clip_grad_norm_(network_->actor_parameters(), t.max_grad_norm);
      torch::nn::utils::clip_grad_norm_(network_->critic_parameters(), t.max_grad_norm);
      actor_optimizer_->step();
      critic_optimizer_->step();
      add_loss(record, loss);
      ++steps;
    }
  }
  average_losses(record, steps);
}

UpdateRecord AnsTrainer::update() {
  const int u = next_update();
  UpdateRecord record;
  record.update = u;
  const auto t0 = Clock::now();
  std::vector<AnsTrace> traces = collect(u, record.forward_s, record.observe_s);
  record.rollout_s = seconds_since(t0);
  for (const auto& trace : traces) add_episode(record, trace.steps, trace.reward, trace.coverage_pct, trace.terminated);
  average_episodes(record);
  const auto t1 = Clock::now();
  learn(traces, u, record);
  record.update_s = seconds_since(t1);
  finish_record(record);
  return record;
}

void AnsTrainer::save_checkpoint() const {
  const auto& dir = options_.run_dir;
  torch::serialize::OutputArchive archive, network, actor_opt, critic_opt;
  write_checkpoint_header(archive, kCheckpointFormat, kCheckpointVersion, neural::kAnsArchitecture);
  network_->save(network);
  actor_optimizer_->save(actor_opt);
  critic_optimizer_->save(critic_opt);
  archive.write("network", network);
  archive.write("actor_optimizer", actor_opt);
  archive.write("critic_optimizer", critic_opt);
  const auto file = dir / "checkpoint.pt";
  neural::save_archive(archive, file, checkpoint_name(file));
  neural::save_ans_network(network_, dir / "model.pt");
  write_learning_curves();
}

void AnsTrainer::load_checkpoint(const std::filesystem::path& file, bool weights_only) {
  const std::string what = checkpoint_name(file);
  torch::serialize::InputArchive archive = neural::load_archive(
      file, what, "a training run directory written by comap train (training.policy ans-cen or ans-decen)", "checkpoint");
  check_checkpoint_format(archive, kCheckpointFormat, kCheckpointVersion, what);
  c10::IValue architecture;
  if (!archive.try_read("comap_architecture", architecture) || !architecture.isString() ||
      architecture.toStringRef() != neural::kAnsArchitecture)
    throw Exception(ErrorCode::kInvalidArgument, what + " holds another network than '" + neural::kAnsArchitecture + "'");
  torch::serialize::InputArchive network, actor_opt, critic_opt;
  try {
    archive.read("network", network);
    network_->load(network);
    if (weights_only) return;
    archive.read("actor_optimizer", actor_opt);
    archive.read("critic_optimizer", critic_opt);
    actor_optimizer_->load(actor_opt);
    critic_optimizer_->load(critic_opt);
  } catch (const c10::Error& e) {
    throw Exception(ErrorCode::kParseError, what + ": its weights or optimiser state do not fit: " +
                                                neural::first_line(e.what_without_backtrace()));
  }
  read_counters(archive, what);
}

}  // namespace comap::training
