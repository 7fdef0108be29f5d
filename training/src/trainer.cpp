#include "comap/training/trainer.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <thread>

#include "comap/core/result.hpp"
#include "comap/core/rng.hpp"
#include "comap/neural/archive.hpp"
#include "comap/neural/model_file.hpp"
#include "comap/neural/planner.hpp"
#include "comap/neural/policy.hpp"
#include "comap/neural/threads.hpp"
#include "comap/plot/learning.hpp"
#include "comap/sim/scene_source.hpp"
#include "comap/training/ans_trainer.hpp"
#include "comap/training/ppo.hpp"

namespace comap::training {

namespace {

using Clock = std::chrono::steady_clock;
double seconds_since(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }

constexpr const char* kCheckpointFormat = "comap.training.checkpoint";
constexpr std::int64_t kCheckpointVersion = 1;

neural::CriticKind critic_kind(const std::string& name) {
  return name == "authors" ? neural::CriticKind::kAuthors : neural::CriticKind::kLight;
}

std::string checkpoint_name(const std::filesystem::path& f) { return "checkpoint '" + f.string() + "'"; }

void write_text(const std::filesystem::path& file, const std::string& text) {
  std::ofstream out(file, std::ios::trunc);
  out << text;
  if (!out) throw Exception(ErrorCode::kIoError, "cannot write '" + file.string() + "'");
}

const char* kCsvHeader =
    "update,episodes,decisions,env_steps,total_env_steps,return,coverage_pct,steps,truncated,policy_loss,value_loss,"
    "entropy,kl,clip_fraction,explained_variance,rollout_s,observe_s,forward_s,update_s,wall_s,gradient_cosine";
// New columns go at the end: cut_log pads an older run's rows there.

std::string csv_row(const UpdateRecord& r) {
  std::ostringstream s;
  s.precision(7);
  s << r.update << ',' << r.episodes << ',' << r.decisions << ',' << r.env_steps << ',' << r.total_env_steps << ','
    << r.episode_return << ',' << r.coverage_pct << ',' << r.steps << ',' << r.truncated << ',' << r.policy_loss << ','
    << r.value_loss << ',' << r.entropy << ',' << r.approx_kl << ',' << r.clip_fraction << ',' << r.explained_variance
    << ',' << r.rollout_s << ',' << r.observe_s << ',' << r.forward_s << ',' << r.update_s << ',' << r.wall_s << ','
    << r.gradient_cosine;
  return s.str();
}

std::string json_row(const UpdateRecord& r) {
  std::ostringstream s;
  s.precision(7);
  s << "{\"update\":" << r.update << ",\"episodes\":" << r.episodes << ",\"decisions\":" << r.decisions
    << ",\"env_steps\":" << r.env_steps << ",\"total_env_steps\":" << r.total_env_steps << ",\"return\":"
    << r.episode_return << ",\"coverage_pct\":" << r.coverage_pct << ",\"steps\":" << r.steps
    << ",\"truncated\":" << r.truncated << ",\"policy_loss\":" << r.policy_loss << ",\"value_loss\":" << r.value_loss
    << ",\"entropy\":" << r.entropy << ",\"kl\":" << r.approx_kl << ",\"clip_fraction\":" << r.clip_fraction
    << ",\"explained_variance\":" << r.explained_variance << ",\"gradient_cosine\":" << r.gradient_cosine
    << ",\"rollout_s\":" << r.rollout_s
    << ",\"observe_s\":" << r.observe_s << ",\"forward_s\":" << r.forward_s << ",\"update_s\":" << r.update_s
    << ",\"wall_s\":" << r.wall_s << "}";
  return s.str();
}

/// Keeps the rows of updates <= `updates` (a resumed run redoes the others).
/// The CSV gets this version's header; a run begun by an older comap gets
/// its new columns, empty in the rows it wrote.
void cut_log(const std::filesystem::path& file, int updates, bool csv) {
  std::ifstream in(file);
  if (!in) return;
  std::string line, kept;
  int n = 0;
  while (std::getline(in, line)) {
    if (csv && n++ == 0) {
      kept += std::string(kCsvHeader) + '\n';
      continue;
    }
    const std::size_t at = csv ? 0 : line.find(':') + 1;
    if (std::atoi(line.c_str() + at) > updates) continue;
    if (csv) {
      const auto columns = [](const std::string& l) { return std::count(l.begin(), l.end(), ',') + 1; };
      for (auto k = columns(line); k < columns(kCsvHeader); ++k) line += ',';
    }
    kept += line + '\n';
  }
  in.close();
  write_text(file, kept);
}

}  // namespace

Config resumed_config(const std::filesystem::path& dir, const std::vector<std::string>& overrides) {
  const Config saved = load_config((dir / "config.yaml").string());
  Config c = saved;
  for (const auto& o : overrides) apply_override(c, o);
  Config same = c;
  same.training.updates = saved.training.updates;
  same.training.checkpoint_every = saved.training.checkpoint_every;
  same.log = saved.log;
  if (to_yaml(same) != to_yaml(saved))
    throw Exception(ErrorCode::kInvalidArgument,
                    "resuming " + dir.string() +
                        ": a resumed run keeps the config in its config.yaml; --set may change only training.updates, "
                        "training.checkpoint_every and log.level");
  return c;
}

namespace {
std::string duration(double s) {
  char buf[32];
  const long t = static_cast<long>(s);
  if (t >= 3600) std::snprintf(buf, sizeof buf, "%ldh%02ldm", t / 3600, t / 60 % 60);
  else std::snprintf(buf, sizeof buf, "%ldm%02lds", t / 60, t % 60);
  return buf;
}
}  // namespace

std::string progress_line(const UpdateRecord& r, int total) {
  const double per_update = r.wall_s / r.update;
  // A round collected elsewhere: the workers know where its time went.
  char forward[48] = "";
  if (r.forward_s > 0) std::snprintf(forward, sizeof forward, " (forward %.1f s)", r.forward_s);
  char line[512];
  std::snprintf(line, sizeof line,
                "update %d/%d | %d episodes, %lld steps, %d decisions | return %+.3f, coverage %.1f %%, %.0f steps%s | "
                "entropy %.3f, kl %+.4f, explained variance %+.2f, gradient cosine %+.2f | "
                "rollout %.1f s%s, update %.1f s | %.0f steps/s | eta %s",
                r.update, total, r.episodes, static_cast<long long>(r.env_steps), r.decisions, r.episode_return,
                r.coverage_pct, r.steps, r.truncated ? (" (" + std::to_string(r.truncated) + " cut)").c_str() : "",
                r.entropy, r.approx_kl, r.explained_variance, r.gradient_cosine, r.rollout_s, forward, r.update_s,
                r.env_steps / std::max(1e-9, r.rollout_s + r.update_s),
                duration(per_update * std::max(0, total - r.update)).c_str());
  return line;
}

std::vector<std::string> training_scenes(const TrainingConfig& config) {
  std::vector<std::string> out;
  std::string item;
  std::istringstream in(config.scenes);
  while (std::getline(in, item, ',')) {
    if (item.empty())
      throw Exception(ErrorCode::kInvalidArgument, "training.scenes '" + config.scenes + "': an empty scene name; "
                                                   "separate names by single commas");
    out.push_back(item);
  }
  if (out.empty()) throw Exception(ErrorCode::kInvalidArgument, "training.scenes is empty: name at least one scene");
  return out;
}

// ---------------------------------------------------------------------------

// ---------------------------------------------------------------- TrainingRun

TrainingRun::TrainingRun(TrainerOptions options) : options_(std::move(options)) {}
TrainingRun::~TrainingRun() = default;

void TrainingRun::claim_run_dir(const std::filesystem::path& dir) {
  if (std::filesystem::exists(dir / "checkpoint.pt"))
    throw Exception(ErrorCode::kAlreadyExists, "training run '" + dir.string() +
                                                   "' has a checkpoint already: resume it (comap train --resume " +
                                                   dir.string() + ") or name another directory");
  std::filesystem::create_directories(dir);
}

void TrainingRun::write_new_run_files() const {
  const auto& dir = options_.run_dir;
  write_text(dir / "config.yaml", to_yaml(options_.config));
  write_text(dir / "log.csv", std::string(kCsvHeader) + "\n");
  write_text(dir / "log.jsonl", "");
}

void TrainingRun::reopen_run_files() const {
  const auto& dir = options_.run_dir;
  cut_log(dir / "log.csv", updates_, true);
  cut_log(dir / "log.jsonl", updates_, false);
  write_text(dir / "config.yaml", to_yaml(options_.config));
}

void TrainingRun::finish_record(UpdateRecord& record) {
  updates_ = record.update;
  total_env_steps_ += record.env_steps;
  wall_s_ += record.rollout_s + record.update_s;
  record.total_env_steps = total_env_steps_;
  record.wall_s = wall_s_;
  log_.push_back(record);
  std::ofstream csv(options_.run_dir / "log.csv", std::ios::app), json(options_.run_dir / "log.jsonl", std::ios::app);
  csv << csv_row(record) << '\n';
  json << json_row(record) << '\n';
  if (!csv || !json)
    throw Exception(ErrorCode::kIoError, "cannot append to the logs in '" + options_.run_dir.string() + "'");
  if (options_.on_update) options_.on_update(record);
}

void TrainingRun::write_learning_curves() const {
  if (updates_ == 0) return;
  const auto& dir = options_.run_dir;
  try {
    const auto log = plot::read_learning_log((dir / "log.csv").string());
    plot::write_learning_curves(log, "training " + dir.filename().string(), (dir / "learning_curves").string());
  } catch (const Exception&) {
    // A figure is a view of the log, never a reason to lose a checkpoint (no gnuplot, say).
  }
}

void TrainingRun::run(const std::function<bool()>& stop) {
  const TrainingConfig& t = options_.config.training;
  if (updates_ >= t.updates) save_checkpoint();  // nothing to do: the weights as they are (0 updates: the initial ones)
  while (updates_ < t.updates) {
    update();
    const bool stopping = stop && stop();
    if (updates_ % t.checkpoint_every == 0 || updates_ == t.updates || stopping) save_checkpoint();
    if (stopping) break;
  }
}

void TrainingRun::write_checkpoint_header(torch::serialize::OutputArchive& archive, const char* format,
                                          std::int64_t version, const std::string& architecture) const {
  archive.write("comap_format", c10::IValue(std::string(format)));
  archive.write("comap_format_version", c10::IValue(version));
  archive.write("comap_architecture", c10::IValue(architecture));
  archive.write("updates", c10::IValue(static_cast<std::int64_t>(updates_)));
  archive.write("total_env_steps", c10::IValue(total_env_steps_));
  archive.write("wall_s", c10::IValue(wall_s_));
}

void TrainingRun::check_checkpoint_format(torch::serialize::InputArchive& archive, const char* format,
                                          std::int64_t version, const std::string& what) {
  c10::IValue f, v;
  if (!archive.try_read("comap_format", f) || !f.isString() || f.toStringRef() != format ||
      !archive.try_read("comap_format_version", v) || !v.isInt())
    throw Exception(ErrorCode::kParseError, what + " has no comap checkpoint header; expected format '" +
                                                std::string(format) + "'");
  if (v.toInt() != version)
    throw Exception(ErrorCode::kInvalidArgument, what + " has format version " + std::to_string(v.toInt()) +
                                                     ", expected " + std::to_string(version));
}

bool TrainingRun::is_checkpoint(const std::filesystem::path& file, const char* format) {
  try {
    torch::serialize::InputArchive archive = neural::load_archive(file, "checkpoint '" + file.string() + "'", "", "checkpoint");
    c10::IValue f;
    return archive.try_read("comap_format", f) && f.isString() && f.toStringRef() == format;
  } catch (const Exception&) {
    return false;  // the model file's reader names the file and what is wrong with it
  }
}

void TrainingRun::read_counters(torch::serialize::InputArchive& archive, const std::string& what) {
  c10::IValue updates, steps, wall;
  if (!archive.try_read("updates", updates) || !archive.try_read("total_env_steps", steps) ||
      !archive.try_read("wall_s", wall))
    throw Exception(ErrorCode::kParseError, what + " lacks its counters");
  updates_ = static_cast<int>(updates.toInt());
  total_env_steps_ = steps.toInt();
  wall_s_ = wall.toDouble();
}

namespace {

/// Graphs the actor scores at once in a PPO update. A padded batch costs
/// every graph the largest one's frontier attention (F² a layer), and over
/// an episode in a large scene F runs from a handful to hundreds: the
/// update sorts its minibatch by F and runs it through the actor in chunks.
constexpr std::size_t kActorChunk = 16;

/// The actor's log-probability of what each sample learns from (PPO the
/// actions taken, imitation the teacher's, robots without one, -1, left
/// out) and its entropy, [chunk.size()] each.
struct ActorTerms {
  torch::Tensor log_prob, entropy;
};
ActorTerms actor_terms(neural::Actor& actor, const std::vector<const Sample*>& chunk, bool imitation,
                       const Config& config) {
  std::vector<neural::Graph> graphs;
  int max_robots = 0;
  for (const Sample* s : chunk) graphs.push_back(s->graph), max_robots = std::max(max_robots, s->graph.robot_count());
  const auto B = static_cast<int64_t>(chunk.size());
  torch::Tensor actions = torch::zeros({B, max_robots}, torch::kInt64);
  torch::Tensor learnt = torch::zeros({B, max_robots}, torch::kBool);
  for (int64_t b = 0; b < B; ++b) {
    const Sample& sample = *chunk[static_cast<std::size_t>(b)];
    const auto& acts = imitation ? sample.teacher_actions : sample.actions;
    for (std::size_t r = 0; r < acts.size(); ++r)
      if (acts[r] >= 0) actions[b][static_cast<int64_t>(r)] = acts[r], learnt[b][static_cast<int64_t>(r)] = true;
  }
  const neural::GraphBatch batch = neural::make_batch(graphs);
  const torch::Tensor logits = policy_logits(actor->forward(batch).logits, batch, config);
  return {neural::log_prob(logits, actions, batch.robot_mask & learnt), neural::entropy(logits, batch.robot_mask)};
}

}  // namespace

void add_episode(UpdateRecord& record, int steps, double reward, double coverage_pct, bool terminated) {
  ++record.episodes;
  record.env_steps += steps;
  record.episode_return += reward;
  record.coverage_pct += coverage_pct;
  record.steps += steps;
  record.truncated += !terminated;
}

void average_episodes(UpdateRecord& record) {
  if (record.episodes == 0) return;
  record.episode_return /= record.episodes, record.coverage_pct /= record.episodes, record.steps /= record.episodes;
}

void add_loss(UpdateRecord& record, const PpoLoss& loss) {
  record.policy_loss += loss.policy.item<double>();
  record.value_loss += loss.value.item<double>();
  record.entropy += loss.entropy.item<double>();
  record.approx_kl += loss.approx_kl;
  record.clip_fraction += loss.clip_fraction;
}

void average_losses(UpdateRecord& record, int minibatches) {
  if (minibatches == 0) return;
  record.policy_loss /= minibatches, record.value_loss /= minibatches, record.entropy /= minibatches;
  record.approx_kl /= minibatches, record.clip_fraction /= minibatches;
}

std::unique_ptr<TrainingRun> start_training(TrainerOptions options) {
  if (options.config.training.policy != "neural") return AnsTrainer::start(std::move(options));
  return Trainer::start(std::move(options));
}

std::unique_ptr<TrainingRun> resume_training(TrainerOptions options) {
  if (options.config.training.policy != "neural") return AnsTrainer::resume(std::move(options));
  return Trainer::resume(std::move(options));
}

// ---------------------------------------------------------------- Trainer

Trainer::Trainer(TrainerOptions options) : TrainingRun(std::move(options)) {
  const Config& c = options_.config;
  if (c.training.policy != "neural")
    throw Exception(ErrorCode::kInvalidArgument, "training.policy '" + c.training.policy +
                                                     "': this learner trains the neural actor only; the ANS baseline "
                                                     "trains in process (comap train without --workers)");
  // The episodes step on the environment pool while libtorch waits, and
  // libtorch runs while the pool waits: each may take every core in turn.
  neural::use_threads(c.training.torch_threads > 0 ? c.training.torch_threads
                                                  : static_cast<int>(std::max(1U, std::thread::hardware_concurrency())));
  // A scene name that cannot be resolved fails here, before any round.
  for (const auto& spec : training_scenes(c.training)) (void)sim::resolve_scene(spec, c);
  if (!c.training.teacher.empty()) (void)planning::make_global_planner(c.training.teacher, c);  // an unknown one fails here
  // A teacher's goal may be a robot cell, which that action space leaves out.
  if (!c.training.teacher.empty() && !c.planning.neural_sample_robot_cells)
    throw Exception(ErrorCode::kInvalidArgument, "training.teacher '" + c.training.teacher +
                                                     "' with planning.neural_sample_robot_cells false: imitation "
                                                     "learns the teacher's goals, robot cells among them; set it true");
  torch::manual_seed(c.seed);
  actor_ = neural::Actor(neural::ActorConfig{
      .use_history = c.training.actor_history,
      .affinity = neural::affinity_from(c.training.actor_affinity, "training.actor_affinity")});
  critic_ = neural::Critic(critic_kind(c.training.critic));
  if (!options_.warm_start.empty()) {
    if (is_checkpoint(options_.warm_start, kCheckpointFormat)) load_checkpoint(options_.warm_start, /*weights_only=*/true);
    else neural::load_actor(actor_, options_.warm_start);
  }
  const auto& t = c.training;
  actor_optimizer_ = std::make_unique<torch::optim::Adam>(actor_->parameters(),
                                                          torch::optim::AdamOptions(t.actor_lr).eps(t.adam_eps));
  critic_optimizer_ = std::make_unique<torch::optim::Adam>(critic_->parameters(),
                                                           torch::optim::AdamOptions(t.critic_lr).eps(t.adam_eps));
}

Trainer::~Trainer() = default;

std::unique_ptr<Trainer> Trainer::start(TrainerOptions options) {
  claim_run_dir(options.run_dir);
  std::unique_ptr<Trainer> t(new Trainer(std::move(options)));
  t->write_new_run_files();
  return t;
}

std::unique_ptr<Trainer> Trainer::resume(TrainerOptions options) {
  options.warm_start.clear();
  std::unique_ptr<Trainer> t(new Trainer(std::move(options)));
  t->load_checkpoint(t->options_.run_dir / "checkpoint.pt");
  t->reopen_run_files();
  return t;
}

/// The critic's estimates of `inputs` ([6, 120, 120] uint8 each), in chunks
/// of a fixed size: the same inputs give the same values however they came in.
std::vector<float> Trainer::values_of(const std::vector<const torch::Tensor*>& inputs) {
  constexpr std::size_t kChunk = 32;
  torch::NoGradGuard no_grad;
  std::vector<float> out;
  out.reserve(inputs.size());
  for (std::size_t at = 0; at < inputs.size(); at += kChunk) {
    std::vector<torch::Tensor> chunk;
    for (std::size_t i = at; i < std::min(inputs.size(), at + kChunk); ++i) chunk.push_back(*inputs[i]);
    const torch::Tensor v = critic_->forward(torch::stack(chunk).to(torch::kFloat32)).contiguous();
    out.insert(out.end(), v.data_ptr<float>(), v.data_ptr<float>() + v.numel());
  }
  return out;
}

void Trainer::learn(Rollout& rollout, int u, UpdateRecord& record) {
  const TrainingConfig& t = options_.config.training;
  // The critic's estimates at collection: the critic has not changed since.
  std::vector<const torch::Tensor*> inputs;
  for (const auto& trace : rollout.traces) {
    for (const auto& s : trace.samples) inputs.push_back(&s.channels);
    if (trace.bootstrap_channels.defined()) inputs.push_back(&trace.bootstrap_channels);
  }
  std::vector<EpisodeReturns> episodes;
  std::vector<const Sample*> samples;
  for (auto& trace : rollout.traces) {
    EpisodeReturns e{&trace.rewards, t.time_discount ? &trace.periods : nullptr, {},
                     trace.bootstrap_channels.defined(), trace.terminated};
    for (const auto& s : trace.samples) e.log_probs.push_back(s.log_prob), samples.push_back(&s);
    episodes.push_back(std::move(e));
  }
  const RoundTargets targets = round_targets(episodes, values_of(inputs), t);
  const int64_t n = targets.size();
  record.decisions = static_cast<int>(n);
  if (n == 0) return;
  record.explained_variance = targets.explained_variance;

  const bool imitation = !t.teacher.empty();
  const auto loss_of = [&](std::vector<std::int64_t> mb) {
    // The loss is a mean over the minibatch, so its order is free: sorted
    // by frontier count, chunks of similar graphs pad to little.
    std::stable_sort(mb.begin(), mb.end(), [&](std::int64_t a, std::int64_t b) {
      return samples[static_cast<std::size_t>(a)]->graph.frontier_count() <
             samples[static_cast<std::size_t>(b)]->graph.frontier_count();
    });
    std::vector<torch::Tensor> log_probs, entropies, channels;
    for (std::size_t at = 0; at < mb.size(); at += kActorChunk) {
      std::vector<const Sample*> chunk;
      for (std::size_t i = at; i < std::min(mb.size(), at + kActorChunk); ++i)
        chunk.push_back(samples[static_cast<std::size_t>(mb[i])]);
      const ActorTerms terms = actor_terms(actor_, chunk, imitation, options_.config);
      log_probs.push_back(terms.log_prob), entropies.push_back(terms.entropy);
    }
    for (const auto i : mb) channels.push_back(samples[static_cast<std::size_t>(i)]->channels);
    const torch::Tensor index = torch::tensor(mb);
    Minibatch m;
    m.log_prob = torch::cat(log_probs);
    m.entropy = torch::cat(entropies);
    m.old_log_prob = targets.old_log_probs.index_select(0, index);
    m.value = critic_->forward(torch::stack(channels).to(torch::kFloat32));
    m.old_value = targets.old_values.index_select(0, index);
    m.returns = targets.returns.index_select(0, index);
    m.advantages = targets.advantages.index_select(0, index);
    return imitation ? imitation_loss(m, t) : ppo_loss(m, t);
  };
  std::vector<std::size_t> per_episode;
  for (const auto& trace : rollout.traces) per_episode.push_back(trace.samples.size());
  record.gradient_cosine = gradient_cosine(
      per_episode, static_cast<std::size_t>(n / t.minibatches),
      [&](const std::vector<std::int64_t>& part) { return loss_of(part).total; }, actor_->parameters());

  Rng rng(stream_seed(options_.config.seed, u, Stream::kMinibatches));
  int steps = 0;
  for (int epoch = 0; epoch < t.epochs; ++epoch) {
    for (auto mb : minibatches(n, t.minibatches, rng)) {
      const PpoLoss loss = loss_of(std::move(mb));
      actor_optimizer_->zero_grad();
      critic_optimizer_->zero_grad();
      loss.total.backward();
      torch::nn::utils::clip_grad_norm_(actor_->parameters(), t.max_grad_norm);
      torch::nn::utils::clip_grad_norm_(critic_->parameters(), t.max_grad_norm);
      actor_optimizer_->step();
      critic_optimizer_->step();
      add_loss(record, loss);
      ++steps;
    }
  }
  average_losses(record, steps);
}

UpdateRecord Trainer::update() {
  const auto t0 = Clock::now();
  if (!worker_) worker_ = std::make_unique<RolloutWorker>(options_.config);
  Rollout rollout = worker_->collect(actor_, round_tasks(options_.config, next_update()));
  return finish_update(rollout, seconds_since(t0));
}

UpdateRecord Trainer::update_with(Rollout rollout, double rollout_s) {
  std::sort(rollout.traces.begin(), rollout.traces.end(),
            [](const Trace& a, const Trace& b) { return a.slot < b.slot; });
  return finish_update(rollout, rollout_s);
}

UpdateRecord Trainer::finish_update(Rollout& rollout, double rollout_s) {
  const int u = next_update();
  UpdateRecord record;
  record.update = u;
  record.rollout_s = rollout_s;
  record.observe_s = rollout.observe_s;
  record.forward_s = rollout.forward_s;
  for (const auto& trace : rollout.traces)
    add_episode(record, trace.steps, trace.reward, trace.coverage_pct, trace.terminated);
  average_episodes(record);
  const auto t1 = Clock::now();
  learn(rollout, u, record);
  record.update_s = seconds_since(t1);
  finish_record(record);
  return record;
}

void Trainer::save_checkpoint() const {
  const auto& dir = options_.run_dir;
  torch::serialize::OutputArchive archive, actor, critic, actor_opt, critic_opt;
  write_checkpoint_header(archive, kCheckpointFormat, kCheckpointVersion, actor_->config().architecture());
  archive.write("comap_critic", c10::IValue(std::string(neural::to_string(critic_->kind()))));
  actor_->save(actor);
  critic_->save(critic);
  actor_optimizer_->save(actor_opt);
  critic_optimizer_->save(critic_opt);
  archive.write("actor", actor);
  archive.write("critic", critic);
  archive.write("actor_optimizer", actor_opt);
  archive.write("critic_optimizer", critic_opt);
  const auto file = dir / "checkpoint.pt";
  neural::save_archive(archive, file, checkpoint_name(file));
  neural::save_actor(actor_, dir / "model.pt");
  write_learning_curves();
}

void Trainer::load_checkpoint(const std::filesystem::path& file, bool weights_only) {
  const std::string what = checkpoint_name(file);
  torch::serialize::InputArchive archive =
      neural::load_archive(file, what, "a training run directory written by comap train", "checkpoint");
  check_checkpoint_format(archive, kCheckpointFormat, kCheckpointVersion, what);
  c10::IValue architecture, critic_name;
  if (!archive.try_read("comap_architecture", architecture) ||
      architecture.toStringRef() != actor_->config().architecture() || !archive.try_read("comap_critic", critic_name) ||
      critic_name.toStringRef() != neural::to_string(critic_->kind()))
    throw Exception(ErrorCode::kInvalidArgument, what + " holds another actor or critic than '" +
                                                     actor_->config().architecture() + "' with the " +
                                                     neural::to_string(critic_->kind()) + " critic (training.critic)");
  torch::serialize::InputArchive actor, critic, actor_opt, critic_opt;
  try {
    archive.read("actor", actor);
    archive.read("critic", critic);
    actor_->load(actor);
    critic_->load(critic);
    if (weights_only) return;  // a new run from another's weights: fresh optimisers and counters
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
