// comap-rollout: a rollout worker of a training run (comap-trainer is the
// learner). It says it is there on train/workers twice a second, takes the
// newest round on train/round and the newest policy on train/policy, and
// once it has the round's policy (its version, and its bytes' CRC-32 as the
// round names it) collects its share of the round's
// episodes in process (training::RolloutWorker, the in-process trainer's
// code) and sends each on train/experience.
//
// It needs no config of its own: the round carries the run's. Scenes are
// named by spec (procedural NAME:SEED, or a file every worker's machine has).
#include <CLI/CLI.hpp>
#include <spdlog/spdlog.h>
#include <unistd.h>
#include <zlib.h>

#include <atomic>
#include <chrono>
#include <mutex>
#include <optional>
#include <thread>

#include "comap/core/version.hpp"
#include "comap/dds/node.hpp"
#include "comap/dds/topics.hpp"
#include "comap/msg/trainPubSubTypes.h"
#include "comap/neural/model_file.hpp"
#include "comap/neural/threads.hpp"
#include "comap/training/experience.hpp"
#include "comap/training/rollout.hpp"

using namespace std::chrono_literals;

namespace comap {
namespace {

struct RolloutArgs {
  dds::NodeArgs node;
  std::string id;   ///< empty: <host>-<pid>
  int threads{0};   ///< libtorch's; 0: the run's training.torch_threads
};

std::string default_id() {
  char host[64] = {};
  ::gethostname(host, sizeof host - 1);
  return std::string(host) + "-" + std::to_string(::getpid());
}

class RolloutService {
 public:
  explicit RolloutService(const RolloutArgs& args)
      : args_(args), id_(args.id.empty() ? default_id() : args.id),
        participant_(args.node.domain, "comap-rollout", args.node.profile),
        health_(participant_, "worker-" + id_, "worker", args.node.health_every, &rejected_) {
    namespace t = dds::topics;
    status_.worker_id(id_);
    status_.state("idle");
    status_w_ = std::make_unique<dds::Writer<msg::RolloutWorkerStatusPubSubType>>(participant_, t::kWorkers,
                                                                                   t::presence());
    experience_w_ = std::make_unique<dds::Writer<msg::ExperienceBatchPubSubType>>(participant_, t::kExperience,
                                                                                  t::experience());
    policy_r_ = std::make_unique<dds::Reader<msg::PolicyUpdatePubSubType>>(participant_, t::kPolicy, t::policy());
    round_r_ = std::make_unique<dds::Reader<msg::TrainingRoundPubSubType>>(participant_, t::kRound,
                                                                           t::training_round());
    heartbeat_ = std::thread([this] { beat(); });
    health_.report(0, 0, "idle", 0, "waiting for a round");
  }
  ~RolloutService() {
    set_state("stopping");
    beating_ = false;
    heartbeat_.join();
  }

  int run() {
    spdlog::info("worker '{}' on domain {}: waiting for a round on train/round", id_, args_.node.domain);
    while (!dds::stop_requested()) {
      while (auto p = dds::take_checked(*policy_r_, rejected_)) {
        policy_ = std::move(*p);
        policy_crc32_ = static_cast<std::uint32_t>(
            crc32(0L, policy_->model().data(), static_cast<uInt>(policy_->model().size())));
      }
      while (auto r = dds::take_checked(*round_r_, rejected_)) round_ = std::move(*r);
      if (round_ && policy_ && policy_->version() == round_->round() && policy_crc32_ == round_->policy_crc32() &&
          std::make_pair(round_->learner(), round_->round()) != done_) {
        done_ = {round_->learner(), round_->round()};
        work(*round_, *policy_);
        continue;
      }
      round_r_->wait(20ms);
    }
    return 0;
  }

 private:
  void work(const msg::TrainingRound& round, const msg::PolicyUpdate& policy) {
    const std::string what = "train/round " + std::to_string(round.round());
    std::vector<training::EpisodeTask> tasks;
    for (const auto& t : round.tasks())
      if (t.worker_id() == id_)
        tasks.push_back({static_cast<int>(t.slot()), t.scene(), t.seed(), t.action_seed()});
    if (tasks.empty()) {
      spdlog::info("{}: nothing for this worker", what);
      return;
    }
    try {
      const Config config = parse_config(round.config(), what + "'s config");
      if (!worker_ || worker_config_ != round.config()) {
        neural::use_threads(args_.threads > 0 ? args_.threads
                            : config.training.torch_threads > 0
                                ? config.training.torch_threads
                                : static_cast<int>(std::max(1U, std::thread::hardware_concurrency())));
        worker_ = std::make_unique<training::RolloutWorker>(config);
        worker_config_ = round.config();
      }
      neural::Actor actor = neural::read_actor(policy.model(), "train/policy version " + std::to_string(policy.version()));
      set_state("collecting", round.learner(), round.round());
      const auto t0 = std::chrono::steady_clock::now();
      training::Rollout rollout = worker_->collect(actor, tasks, [] { return dds::stop_requested(); });
      if (rollout.traces.empty()) return;  // stopped
      set_state("sending", round.learner(), round.round());
      std::size_t bytes = 0, samples = 0;
      for (const auto& trace : rollout.traces) {
        msg::ExperienceBatch e;
        e.learner(round.learner());
        e.round(round.round());
        e.policy_version(policy.version());
        e.worker_id(id_);
        e.slot(static_cast<std::uint32_t>(trace.slot));
        e.samples(static_cast<std::uint32_t>(trace.samples.size()));
        e.payload(training::encode_trace(trace));
        bytes += e.payload().size();
        samples += trace.samples.size();
        experience_w_->write(e);
        std::lock_guard<std::mutex> lock(mutex_);
        status_.episodes(status_.episodes() + 1);
        status_.samples(status_.samples() + trace.samples.size());
        status_.bytes(status_.bytes() + e.payload().size());
      }
      spdlog::info("{}: {} episode(s), {} decisions collected in {:.1f} s, sent in {} bytes", what, tasks.size(),
                   samples,
                   std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(), bytes);
    } catch (const Exception& e) {
      // A round this worker cannot run (a scene it cannot build, a policy it
      // cannot load) is said once; the learner counts its episodes as lost
      // at the timeout, and the next round is tried afresh.
      rejected_.reject(dds::reason::kFailed, what + ": " + e.what());
    }
    set_state("idle", round.learner(), round.round());
  }

  void set_state(const std::string& state, std::uint64_t learner = 0, std::uint32_t round = 0) {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      status_.state(state);
      if (learner) status_.learner(learner), status_.round(round);
    }
    publish();
    // services/health too (from this thread alone): `comap status` lists the
    // worker, and `comap status --expect worker-ID` is its liveness probe.
    health_.report(0, status_.round(), state, rejected_.count(), "round " + std::to_string(status_.round()));
  }
  void publish() {
    std::lock_guard<std::mutex> lock(mutex_);
    status_w_->write(status_);
  }
  void beat() {
    while (beating_) {
      publish();
      for (int i = 0; i < 10 && beating_; ++i) std::this_thread::sleep_for(50ms);
    }
  }

  RolloutArgs args_;
  std::string id_;
  dds::Participant participant_;
  dds::Health health_;
  std::unique_ptr<dds::Writer<msg::RolloutWorkerStatusPubSubType>> status_w_;
  std::unique_ptr<dds::Writer<msg::ExperienceBatchPubSubType>> experience_w_;
  std::unique_ptr<dds::Reader<msg::PolicyUpdatePubSubType>> policy_r_;
  std::unique_ptr<dds::Reader<msg::TrainingRoundPubSubType>> round_r_;
  std::optional<msg::PolicyUpdate> policy_;
  std::uint32_t policy_crc32_{0};  // of policy_'s model bytes
  std::optional<msg::TrainingRound> round_;
  std::pair<std::uint64_t, std::uint32_t> done_{0, 0};
  std::unique_ptr<training::RolloutWorker> worker_;
  std::string worker_config_;  // the round config worker_ was made with
  dds::Rejections rejected_;
  std::mutex mutex_;  // status_, written by the heartbeat too
  msg::RolloutWorkerStatus status_;
  std::atomic<bool> beating_{true};
  std::thread heartbeat_;
};

}  // namespace
}  // namespace comap

int main(int argc, char** argv) {
  comap::RolloutArgs args;
  CLI::App app{"comap-rollout: a rollout worker of a training run (comap-trainer), over DDS"};
  app.option_defaults()->always_capture_default();
  app.set_version_flag("--version", comap::version_line("comap-rollout"));
  args.node.add_to(app);
  app.add_option("--id", args.id, "this worker's id on train/workers (default: <host>-<pid>)");
  app.add_option("--threads", args.threads, "libtorch's threads (0: the run's training.torch_threads)")
      ->check(comap::dds::integer_at_least(0));
  CLI11_PARSE(app, argc, argv);
  return comap::dds::run_node("comap-rollout", args.node, [&](const comap::Config&) {
    comap::RolloutService service(args);
    return service.run();
  });
}
