// comap-trainer: the learner of a training run whose episodes rollout
// workers (comap-rollout) collect, here or on other machines, over DDS.
//
// A round: the learner publishes policy version v on train/policy (the actor
// after v - 1 updates) and round v on train/round, its episodes shared among
// the workers alive on train/workers; each worker collects its share with
// version v and sends every episode on train/experience. The learner updates
// once the round's episodes are in from every worker still alive, or after
// --round-timeout without those of the silent ones (counted as lost and
// logged); an episode of another round or policy is dropped and counted.
// Workers join and leave at any time: one that joins gets work from the next
// round on. Killed and started again with --resume, the learner continues
// from its checkpoint and the workers from its next round.
//
// The run directory is the in-process trainer's (comap train --inproc): the
// same config.yaml, logs, curves, model.pt and checkpoint.pt, and with the
// same seeds and config the same weights after every update.
#include <CLI/CLI.hpp>
#include <spdlog/spdlog.h>
#include <zlib.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <map>
#include <optional>
#include <thread>

#include "comap/core/version.hpp"
#include "comap/dds/node.hpp"
#include "comap/dds/topics.hpp"
#include "comap/msg/trainPubSubTypes.h"
#include "comap/neural/model_file.hpp"
#include "comap/training/experience.hpp"
#include "comap/training/round.hpp"
#include "comap/training/trainer.hpp"

using namespace std::chrono_literals;

namespace comap {
namespace {

using Clock = std::chrono::steady_clock;
double seconds_since(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }

struct TrainerArgs {
  dds::NodeArgs node;
  std::string out{"out/train"}, resume, init;
  double round_timeout_s{900};
  double worker_lease_s{3};
  int min_workers{1};
};

class LearnerService {
 public:
  LearnerService(const TrainerArgs& args, const Config& config)
      : args_(args),
        learner_(static_cast<std::uint64_t>(std::chrono::system_clock::now().time_since_epoch().count())),
        participant_(args.node.domain, "comap-trainer", args.node.profile),
        health_(participant_, "trainer", "trainer", args.node.health_every, &rejected_) {
    training::TrainerOptions o;
    o.config = config;
    o.run_dir = args.resume.empty() ? args.out : args.resume;
    o.warm_start = args.init;
    const int total = config.training.updates;
    o.on_update = [total](const training::UpdateRecord& r) { spdlog::info("{}", training::progress_line(r, total)); };
    trainer_ = args.resume.empty() ? training::Trainer::start(o) : training::Trainer::resume(o);
    if (!args.resume.empty()) spdlog::info("resuming {} from update {}", o.run_dir.string(), trainer_->updates_done());
    run_dir_ = o.run_dir.string();
    namespace t = dds::topics;
    policy_w_ = std::make_unique<dds::Writer<msg::PolicyUpdatePubSubType>>(participant_, t::kPolicy, t::policy());
    round_w_ = std::make_unique<dds::Writer<msg::TrainingRoundPubSubType>>(participant_, t::kRound, t::training_round());
    status_w_ = std::make_unique<dds::Writer<msg::TrainingStatusPubSubType>>(participant_, t::kTrainingStatus,
                                                                             t::training_round());
    experience_r_ = std::make_unique<dds::Reader<msg::ExperienceBatchPubSubType>>(participant_, t::kExperience,
                                                                                  t::experience());
    workers_r_ = std::make_unique<dds::Reader<msg::RolloutWorkerStatusPubSubType>>(participant_, t::kWorkers,
                                                                                   t::presence());
  }

  int run() {
    const int total = trainer_->config().training.updates;
    const std::string& teacher = trainer_->config().training.teacher;
    spdlog::info("run {}: {} episodes a round, up to update {}, {}; waiting for rollout workers on domain {}", run_dir_,
                 trainer_->config().training.environments, total,
                 teacher.empty() ? std::string("PPO") : "imitating " + teacher, args_.node.domain);
    while (trainer_->updates_done() < total && !dds::stop_requested()) {
      const auto workers = wait_for_workers();
      if (workers.empty()) break;  // stopped
      const int u = trainer_->next_update();
      training::RoundBook book(u, training::round_tasks(trainer_->config(), u), workers);
      const auto t0 = Clock::now();
      publish_round(book);
      if (!collect(book)) break;
      training::Rollout rollout = book.take();
      if (rollout.traces.empty()) {
        spdlog::warn("round {}: no episode came back; the round again", u);
        continue;
      }
      trainer_->update_with(std::move(rollout), seconds_since(t0));
      if (trainer_->updates_done() % trainer_->config().training.checkpoint_every == 0 ||
          trainer_->updates_done() == total)
        trainer_->save_checkpoint();
      publish_status("collecting");
    }
    // A stop checkpoints the updates done; done, the last one did already.
    if (trainer_->updates_done() < total || total == 0) trainer_->save_checkpoint();
    publish_status(trainer_->updates_done() >= total ? "done" : "stopped");
    status_w_->wait_for_acknowledgments(2s);  // the last word reaches those who follow the run
    spdlog::info("{} updates done; checkpoint, model.pt and logs in {}", trainer_->updates_done(), run_dir_);
    return 0;
  }

 private:
  /// Who is alive on train/workers: heard within the lease, and not stopping.
  std::vector<std::string> live_workers() {
    while (auto s = dds::take_checked_sample(*workers_r_, rejected_)) {
      const auto& w = *s->data;
      if (w.state() == "stopping") heard_.erase(w.worker_id());
      else heard_[w.worker_id()] = Clock::now();
    }
    std::vector<std::string> out;
    for (auto it = heard_.begin(); it != heard_.end();) {
      if (seconds_since(it->second) > args_.worker_lease_s) {
        it = heard_.erase(it);
        continue;
      }
      out.push_back(it->first);
      ++it;
    }
    return out;
  }

  std::vector<std::string> wait_for_workers() {
    auto last_said = Clock::now() - 1h;
    while (!dds::stop_requested()) {
      auto workers = live_workers();
      if (static_cast<int>(workers.size()) >= args_.min_workers) return workers;
      if (seconds_since(last_said) > 10) {
        spdlog::info("round {}: {} of {} rollout worker(s) on train/workers; waiting", trainer_->next_update(),
                     workers.size(), args_.min_workers);
        publish_status("waiting for workers");
        last_said = Clock::now();
      }
      std::this_thread::sleep_for(50ms);
    }
    return {};
  }

  void publish_round(const training::RoundBook& book) {
    const int u = book.round();
    msg::PolicyUpdate p;
    p.version(static_cast<std::uint32_t>(u));
    p.architecture(trainer_->actor()->config().architecture());
    p.model(neural::model_bytes(trainer_->actor()));
    p.origin("comap-trainer " + run_dir_ + " after update " + std::to_string(u - 1));
    policy_w_->write(p);
    msg::TrainingRound r;
    r.learner(learner_);
    r.round(static_cast<std::uint32_t>(u));
    r.policy_crc32(static_cast<std::uint32_t>(crc32(0L, p.model().data(), static_cast<uInt>(p.model().size()))));
    r.config(to_yaml(trainer_->config()));
    for (const auto& t : book.tasks()) {
      msg::EpisodeTask m;
      m.slot(static_cast<std::uint32_t>(t.slot));
      m.scene(t.scene);
      m.seed(t.seed);
      m.action_seed(t.action_seed);
      m.worker_id(book.worker_of(t.slot));
      r.tasks().push_back(std::move(m));
    }
    round_w_->write(r);
    std::string who;
    for (const auto& w : book.workers()) who += (who.empty() ? "" : ", ") + w;
    spdlog::info("round {}: {} episodes to {} worker(s) ({}), policy version {} ({} bytes)", u, book.tasks().size(),
                 book.workers().size(), who, u, p.model().size());
    publish_status("collecting");
  }

  /// Until every episode of the round is in or lost; false when stopped.
  bool collect(training::RoundBook& book) {
    const auto t0 = Clock::now();
    auto last_status = Clock::now();
    while (!book.complete()) {
      if (dds::stop_requested()) return false;
      while (auto s = dds::take_checked_sample(*experience_r_, rejected_)) take(book, *s->data, dds::sender_of(s->info));
      const auto live = live_workers();
      for (const auto& w : book.waiting_on())
        if (std::find(live.begin(), live.end(), w) == live.end()) {
          const int n = book.drop(w);
          lost_ += static_cast<std::uint32_t>(n);
          spdlog::warn("round {}: worker '{}' went silent; its {} episode(s) are lost to this round", book.round(), w, n);
        }
      if (!book.complete() && seconds_since(t0) > args_.round_timeout_s) {
        const auto waiting = book.waiting_on();
        const int n = book.drop_all();
        lost_ += static_cast<std::uint32_t>(n);
        std::string who;
        for (const auto& w : waiting) who += (who.empty() ? "" : ", ") + w;
        spdlog::warn("round {}: timed out after {:.0f} s; {} episode(s) of {} lost to this round", book.round(),
                     args_.round_timeout_s, n, who);
      }
      if (seconds_since(last_status) > 2) publish_status("collecting"), last_status = Clock::now();
      experience_r_->wait(20ms);
    }
    if (book.lost() > 0)
      spdlog::info("round {}: learning from {} of {} episodes", book.round(), book.tasks().size() - book.lost(),
                   book.tasks().size());
    return true;
  }

  void take(training::RoundBook& book, const msg::ExperienceBatch& e, const std::string& sender) {
    const std::string what = "train/experience from '" + e.worker_id() + "', round " + std::to_string(e.round()) +
                             ", slot " + std::to_string(e.slot());
    const auto offer = e.learner() != learner_ ? training::RoundBook::Offer::kStale
                                               : book.check(static_cast<int>(e.round()),
                                                            static_cast<int>(e.policy_version()), e.worker_id(),
                                                            static_cast<int>(e.slot()));
    if (offer != training::RoundBook::Offer::kTaken) {
      ++stale_;
      const char* why = offer == training::RoundBook::Offer::kStale     ? "of another round or policy"
                        : offer == training::RoundBook::Offer::kForeign ? "not given to that worker"
                                                                        : "in already or lost";
      spdlog::debug("{}: dropped, {}", what, why);
      return;
    }
    try {
      training::Trace trace = training::decode_trace(e.payload(), what);
      if (trace.slot != static_cast<int>(e.slot())) throw Exception(ErrorCode::kParseError, what + ": its payload is slot " +
                                                                                       std::to_string(trace.slot));
      book.add(std::move(trace));
    } catch (const Exception& ex) {
      ++refused_;
      rejected_.reject(dds::reason::kBadSize, ex.what(), sender);
    }
  }

  void publish_status(const std::string& state) {
    msg::TrainingStatus s;
    s.run(run_dir_);
    s.state(state);
    s.update(static_cast<std::uint32_t>(trainer_->updates_done()));
    s.updates(static_cast<std::uint32_t>(trainer_->config().training.updates));
    s.round(static_cast<std::uint32_t>(trainer_->next_update()));
    if (!trainer_->log().empty()) {
      const auto& r = trainer_->log().back();
      s.env_steps(static_cast<std::uint64_t>(r.total_env_steps));
      s.episode_return(r.episode_return);
      s.coverage_pct(r.coverage_pct);
      s.policy_loss(r.policy_loss);
      s.value_loss(r.value_loss);
      s.entropy(r.entropy);
      s.explained_variance(r.explained_variance);
    }
    std::uint64_t decisions = 0;
    for (const auto& r : trainer_->log()) decisions += static_cast<std::uint64_t>(r.decisions);
    s.decisions(decisions);
    for (const auto& [w, at] : heard_) s.workers().push_back(w);
    s.lost_episodes(lost_);
    s.stale_batches(stale_);
    s.refused_batches(refused_);
    status_w_->write(s);
    // services/health too: what `comap status` lists and its --expect probes.
    char detail[96];
    std::snprintf(detail, sizeof detail, "update %u of %u, %zu worker(s)", s.update(), s.updates(), heard_.size());
    health_.report(0, s.update(), state, rejected_.count(), detail);
  }

  TrainerArgs args_;
  std::uint64_t learner_;
  dds::Participant participant_;
  dds::Health health_;
  std::unique_ptr<training::Trainer> trainer_;
  std::string run_dir_;
  std::unique_ptr<dds::Writer<msg::PolicyUpdatePubSubType>> policy_w_;
  std::unique_ptr<dds::Writer<msg::TrainingRoundPubSubType>> round_w_;
  std::unique_ptr<dds::Writer<msg::TrainingStatusPubSubType>> status_w_;
  std::unique_ptr<dds::Reader<msg::ExperienceBatchPubSubType>> experience_r_;
  std::unique_ptr<dds::Reader<msg::RolloutWorkerStatusPubSubType>> workers_r_;
  std::map<std::string, Clock::time_point> heard_;
  dds::Rejections rejected_;
  std::uint32_t lost_{0}, stale_{0}, refused_{0};
};

}  // namespace
}  // namespace comap

int main(int argc, char** argv) {
  comap::TrainerArgs args;
  CLI::App app{"comap-trainer: the learner of a training run collected by rollout workers (comap-rollout) over DDS"};
  app.option_defaults()->always_capture_default();
  app.set_version_flag("--version", comap::version_line("comap-trainer"));
  args.node.add_to(app);
  auto* out = app.add_option("--out", args.out, "a new run's directory (checkpoint, model.pt, logs, curves)");
  auto* resume = app.add_option("--resume", args.resume, "continue the run in this directory from its checkpoint");
  out->excludes(resume);
  app.add_option("--init", args.init, "a model file the actor starts from, or a run's checkpoint.pt its actor and critic start from (a new run)")->excludes(resume);
  app.add_option("--round-timeout", args.round_timeout_s,
                 "seconds the learner waits for a round's episodes before it learns from those that came")
      ->check(comap::dds::finite_number())
      ->check(CLI::PositiveNumber);
  app.add_option("--worker-lease", args.worker_lease_s,
                 "seconds a worker may be silent on train/workers before it counts as gone")
      ->check(comap::dds::finite_number())
      ->check(CLI::PositiveNumber);
  app.add_option("--min-workers", args.min_workers, "live workers a round waits for before it starts")
      ->check(comap::dds::integer_at_least(1));
  CLI11_PARSE(app, argc, argv);
  if (!args.resume.empty()) {
    // A resumed run keeps its config.yaml; --set may change how long it goes on.
    return comap::dds::run_node("comap-trainer", args.node, [&](const comap::Config&) {
      comap::LearnerService service(args, comap::training::resumed_config(args.resume, args.node.overrides));
      return service.run();
    });
  }
  return comap::dds::run_node("comap-trainer", args.node, [&](const comap::Config& config) {
    comap::LearnerService service(args, config);
    return service.run();
  });
}
