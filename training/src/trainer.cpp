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
    "entropy,kl,clip_fraction,explained_variance,rollout_s,observe_s,forward_s,update_s,wall_s";

std::string csv_row(const UpdateRecord& r) {
  std::ostringstream s;
  s.precision(7);
  s << r.update << ',' << r.episodes << ',' << r.decisions << ',' << r.env_steps << ',' << r.total_env_steps << ','
    << r.episode_return << ',' << r.coverage_pct << ',' << r.steps << ',' << r.truncated << ',' << r.policy_loss << ','
    << r.value_loss << ',' << r.entropy << ',' << r.approx_kl << ',' << r.clip_fraction << ',' << r.explained_variance
    << ',' << r.rollout_s << ',' << r.observe_s << ',' << r.forward_s << ',' << r.update_s << ',' << r.wall_s;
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
    << ",\"explained_variance\":" << r.explained_variance << ",\"rollout_s\":" << r.rollout_s
    << ",\"observe_s\":" << r.observe_s << ",\"forward_s\":" << r.forward_s << ",\"update_s\":" << r.update_s
    << ",\"wall_s\":" << r.wall_s << "}";
  return s.str();
}

/// Keeps the header and the rows of updates <= `updates` (a resumed run redoes the others).
void cut_log(const std::filesystem::path& file, int updates, bool csv) {
  std::ifstream in(file);
  if (!in) return;
  std::string line, kept;
  int n = 0;
  while (std::getline(in, line)) {
    if (csv && n++ == 0) {
      kept += line + '\n';
      continue;
    }
    const std::size_t at = csv ? 0 : line.find(':') + 1;
    if (std::atoi(line.c_str() + at) <= updates) kept += line + '\n';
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
                "entropy %.3f, kl %+.4f, explained variance %+.2f | rollout %.1f s%s, update %.1f s | "
                "%.0f steps/s | eta %s",
                r.update, total, r.episodes, static_cast<long long>(r.env_steps), r.decisions, r.episode_return,
                r.coverage_pct, r.steps, r.truncated ? (" (" + std::to_string(r.truncated) + " cut)").c_str() : "",
                r.entropy, r.approx_kl, r.explained_variance, r.rollout_s, forward, r.update_s,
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

Trainer::Trainer(TrainerOptions options) : options_(std::move(options)) {
  const Config& c = options_.config;
  // The episodes step on the environment pool while libtorch waits, and
  // libtorch runs while the pool waits: each may take every core in turn.
  neural::use_threads(c.training.torch_threads > 0 ? c.training.torch_threads
                                                  : static_cast<int>(std::max(1U, std::thread::hardware_concurrency())));
  // A scene name that cannot be resolved fails here, before any round.
  for (const auto& spec : training_scenes(c.training)) (void)sim::resolve_scene(spec, c);
  if (!c.training.teacher.empty()) (void)planning::make_global_planner(c.training.teacher, c);  // an unknown one fails here
  torch::manual_seed(c.seed);
  actor_ = neural::Actor(neural::ActorConfig{
      .use_history = c.training.actor_history,
      .affinity = neural::affinity_from(c.training.actor_affinity, "training.actor_affinity")});
  critic_ = neural::Critic(critic_kind(c.training.critic));
  if (!options_.warm_start.empty()) {
    if (is_checkpoint(options_.warm_start)) load_checkpoint(options_.warm_start, /*weights_only=*/true);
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
  const auto dir = options.run_dir;
  if (std::filesystem::exists(dir / "checkpoint.pt"))
    throw Exception(ErrorCode::kAlreadyExists, "training run '" + dir.string() +
                                                   "' has a checkpoint already: resume it (comap train --resume " +
                                                   dir.string() + ") or name another directory");
  std::filesystem::create_directories(dir);
  std::unique_ptr<Trainer> t(new Trainer(std::move(options)));
  write_text(dir / "config.yaml", to_yaml(t->options_.config));
  write_text(dir / "log.csv", std::string(kCsvHeader) + "\n");
  write_text(dir / "log.jsonl", "");
  return t;
}

std::unique_ptr<Trainer> Trainer::resume(TrainerOptions options) {
  options.warm_start.clear();
  std::unique_ptr<Trainer> t(new Trainer(std::move(options)));
  t->load_checkpoint(t->options_.run_dir / "checkpoint.pt");
  cut_log(t->options_.run_dir / "log.csv", t->updates_, true);
  cut_log(t->options_.run_dir / "log.jsonl", t->updates_, false);
  write_text(t->options_.run_dir / "config.yaml", to_yaml(t->options_.config));  // its updates may have changed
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
  const std::vector<float> estimates = values_of(inputs);
  std::size_t next_estimate = 0;

  std::vector<const Sample*> samples;
  std::vector<float> advantages, returns, old_values, old_log_probs;
  for (auto& trace : rollout.traces) {
    std::vector<float> values(estimates.begin() + static_cast<std::ptrdiff_t>(next_estimate),
                              estimates.begin() + static_cast<std::ptrdiff_t>(next_estimate + trace.samples.size()));
    next_estimate += trace.samples.size();
    const float bootstrap = trace.bootstrap_channels.defined() ? estimates[next_estimate++] : 0.0F;
    if (trace.samples.empty()) continue;
    trace.rewards.resize(trace.samples.size(), 0.0f);  // a sample whose period never closed earns nothing
    const Advantages a = gae(trace.rewards, values, bootstrap, trace.terminated, t.gamma, t.gae_lambda);
    for (std::size_t k = 0; k < trace.samples.size(); ++k) {
      samples.push_back(&trace.samples[k]);
      advantages.push_back(a.advantages[k]);
      returns.push_back(a.returns[k]);
      old_values.push_back(values[k]);
      old_log_probs.push_back(trace.samples[k].log_prob);
    }
  }
  const auto n = static_cast<int64_t>(samples.size());
  record.decisions = static_cast<int>(n);
  if (n == 0) return;
  const torch::Tensor adv_all =
      normalise_advantages(torch::tensor(advantages), torch::ones({n}, torch::kBool));
  const torch::Tensor ret_all = torch::tensor(returns), old_v_all = torch::tensor(old_values),
                      old_lp_all = torch::tensor(old_log_probs);
  {
    const double var_ret = ret_all.var(false).item<double>();
    record.explained_variance = var_ret > 0 ? 1.0 - (ret_all - old_v_all).var(false).item<double>() / var_ret : 0.0;
  }

  const bool imitation = !t.teacher.empty();
  Rng rng(stream_seed(options_.config.seed, u, Stream::kMinibatches));
  int steps = 0;
  for (int epoch = 0; epoch < t.epochs; ++epoch) {
    for (const auto& mb : minibatches(n, t.minibatches, rng)) {
      std::vector<neural::Graph> graphs;
      std::vector<torch::Tensor> channels;
      int max_robots = 0;
      for (const auto i : mb) {
        graphs.push_back(samples[static_cast<std::size_t>(i)]->graph);
        channels.push_back(samples[static_cast<std::size_t>(i)]->channels);
        max_robots = std::max(max_robots, graphs.back().robot_count());
      }
      const auto B = static_cast<int64_t>(mb.size());
      // What the actor learns to give: PPO the actions taken, imitation the
      // teacher's, robots without one (-1) left out.
      torch::Tensor actions = torch::zeros({B, max_robots}, torch::kInt64);
      torch::Tensor learnt = torch::zeros({B, max_robots}, torch::kBool);
      for (int64_t b = 0; b < B; ++b) {
        const Sample& sample = *samples[static_cast<std::size_t>(mb[static_cast<std::size_t>(b)])];
        const auto& acts = imitation ? sample.teacher_actions : sample.actions;
        for (std::size_t r = 0; r < acts.size(); ++r)
          if (acts[r] >= 0) actions[b][static_cast<int64_t>(r)] = acts[r], learnt[b][static_cast<int64_t>(r)] = true;
      }
      const torch::Tensor index = torch::tensor(mb);
      const neural::GraphBatch batch = neural::make_batch(graphs);
      const torch::Tensor logits = actor_->forward(batch).logits;
      Minibatch m;
      m.log_prob = neural::log_prob(logits, actions, batch.robot_mask & learnt);
      m.entropy = neural::entropy(logits, batch.robot_mask);
      m.old_log_prob = old_lp_all.index_select(0, index);
      m.value = critic_->forward(torch::stack(channels).to(torch::kFloat32));
      m.old_value = old_v_all.index_select(0, index);
      m.returns = ret_all.index_select(0, index);
      m.advantages = adv_all.index_select(0, index);
      const PpoLoss loss = imitation ? imitation_loss(m, t) : ppo_loss(m, t);
      actor_optimizer_->zero_grad();
      critic_optimizer_->zero_grad();
      loss.total.backward();
      torch::nn::utils::clip_grad_norm_(actor_->parameters(), t.max_grad_norm);
      torch::nn::utils::clip_grad_norm_(critic_->parameters(), t.max_grad_norm);
      actor_optimizer_->step();
      critic_optimizer_->step();
      record.policy_loss += loss.policy.item<double>();
      record.value_loss += loss.value.item<double>();
      record.entropy += loss.entropy.item<double>();
      record.approx_kl += loss.approx_kl;
      record.clip_fraction += loss.clip_fraction;
      ++steps;
    }
  }
  record.policy_loss /= steps, record.value_loss /= steps, record.entropy /= steps;
  record.approx_kl /= steps, record.clip_fraction /= steps;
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
  for (const auto& trace : rollout.traces) {
    ++record.episodes;
    record.env_steps += trace.steps;
    record.episode_return += trace.reward;
    record.coverage_pct += trace.coverage_pct;
    record.steps += trace.steps;
    record.truncated += !trace.terminated;
  }
  if (record.episodes > 0)
    record.episode_return /= record.episodes, record.coverage_pct /= record.episodes, record.steps /= record.episodes;
  const auto t1 = Clock::now();
  learn(rollout, u, record);
  record.update_s = seconds_since(t1);
  updates_ = u;
  total_env_steps_ += record.env_steps;
  wall_s_ += rollout_s + record.update_s;
  record.total_env_steps = total_env_steps_;
  record.wall_s = wall_s_;
  log_.push_back(record);
  append_log(record);
  if (options_.on_update) options_.on_update(record);
  return record;
}

void Trainer::append_log(const UpdateRecord& r) const {
  std::ofstream csv(options_.run_dir / "log.csv", std::ios::app), json(options_.run_dir / "log.jsonl", std::ios::app);
  csv << csv_row(r) << '\n';
  json << json_row(r) << '\n';
  if (!csv || !json) throw Exception(ErrorCode::kIoError, "cannot append to the logs in '" + options_.run_dir.string() + "'");
}

void Trainer::run(const std::function<bool()>& stop) {
  const TrainingConfig& t = options_.config.training;
  if (updates_ >= t.updates) save_checkpoint();  // nothing to do: the weights as they are (0 updates: the initial ones)
  while (updates_ < t.updates) {
    update();
    const bool stopping = stop && stop();
    if (updates_ % t.checkpoint_every == 0 || updates_ == t.updates || stopping) save_checkpoint();
    if (stopping) break;
  }
}

void Trainer::save_checkpoint() const {
  const auto& dir = options_.run_dir;
  torch::serialize::OutputArchive archive, actor, critic, actor_opt, critic_opt;
  archive.write("comap_format", c10::IValue(std::string(kCheckpointFormat)));
  archive.write("comap_format_version", c10::IValue(kCheckpointVersion));
  archive.write("comap_architecture", c10::IValue(actor_->config().architecture()));
  archive.write("comap_critic", c10::IValue(std::string(neural::to_string(critic_->kind()))));
  archive.write("updates", c10::IValue(static_cast<std::int64_t>(updates_)));
  archive.write("total_env_steps", c10::IValue(total_env_steps_));
  archive.write("wall_s", c10::IValue(wall_s_));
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
  if (updates_ > 0) {
    try {
      const auto log = plot::read_learning_log((dir / "log.csv").string());
      plot::write_learning_curves(log, "training " + dir.filename().string(), (dir / "learning_curves").string());
    } catch (const Exception&) {
      // A figure is a view of the log, never a reason to lose a checkpoint (no gnuplot, say).
    }
  }
}

bool Trainer::is_checkpoint(const std::filesystem::path& file) {
  try {
    torch::serialize::InputArchive archive = neural::load_archive(file, checkpoint_name(file), "", "checkpoint");
    c10::IValue format;
    return archive.try_read("comap_format", format) && format.isString() && format.toStringRef() == kCheckpointFormat;
  } catch (const Exception&) {
    return false;  // load_actor names the file and what is wrong with it
  }
}

void Trainer::load_checkpoint(const std::filesystem::path& file, bool weights_only) {
  torch::serialize::InputArchive archive =
      neural::load_archive(file, checkpoint_name(file), "a training run directory written by comap train", "checkpoint");
  c10::IValue format, version, architecture, critic_name, updates, steps, wall;
  if (!archive.try_read("comap_format", format) || !format.isString() || format.toStringRef() != kCheckpointFormat ||
      !archive.try_read("comap_format_version", version) || !version.isInt())
    throw Exception(ErrorCode::kParseError, checkpoint_name(file) + " has no comap checkpoint header; expected format '" +
                                                std::string(kCheckpointFormat) + "'");
  if (version.toInt() != kCheckpointVersion)
    throw Exception(ErrorCode::kInvalidArgument, checkpoint_name(file) + " has format version " +
                                                     std::to_string(version.toInt()) + ", expected " +
                                                     std::to_string(kCheckpointVersion));
  if (!archive.try_read("comap_architecture", architecture) ||
      architecture.toStringRef() != actor_->config().architecture() || !archive.try_read("comap_critic", critic_name) ||
      critic_name.toStringRef() != neural::to_string(critic_->kind()))
    throw Exception(ErrorCode::kInvalidArgument, checkpoint_name(file) + " holds another actor or critic than '" +
                                                     actor_->config().architecture() + "' with the " +
                                                     neural::to_string(critic_->kind()) + " critic (training.critic)");
  if (!archive.try_read("updates", updates) || !archive.try_read("total_env_steps", steps) ||
      !archive.try_read("wall_s", wall))
    throw Exception(ErrorCode::kParseError, checkpoint_name(file) + " lacks its counters");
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
    throw Exception(ErrorCode::kParseError, checkpoint_name(file) + ": its weights or optimiser state do not fit: " +
                                                neural::first_line(e.what_without_backtrace()));
  }
  updates_ = static_cast<int>(updates.toInt());
  total_env_steps_ = steps.toInt();
  wall_s_ = wall.toDouble();
}

}  // namespace comap::training
