#include "train.hpp"

#include <unistd.h>

#include <atomic>
#include <csignal>
#include <cstdio>
#include <filesystem>

#include <fstream>
#include <thread>

#include "comap/core/result.hpp"
#include "comap/training/trainer.hpp"
#include "services.hpp"

namespace comap::cli {

namespace {

std::atomic<bool> g_stop{false};
void on_interrupt(int) { g_stop = true; }

}  // namespace

int run_train(const TrainRequest& request) {
  training::TrainerOptions o;
  const bool resuming = !request.resume.empty();
  o.run_dir = resuming ? request.resume : request.out;
  o.config = resuming ? training::resumed_config(o.run_dir, request.overrides) : request.config;
  o.warm_start = request.init;
  const int total = o.config.training.updates;
  o.on_update = [total](const training::UpdateRecord& r) {
    std::fprintf(stderr, "%s\n", training::progress_line(r, total).c_str());
  };
  const auto& t = o.config.training;
  const std::string how = (t.policy == "neural" ? "" : t.policy + " by ") + (t.teacher.empty() ? "PPO" : "imitating " + t.teacher);
  const std::string critic = t.policy == "neural" ? t.critic + " critic" : "its value head as critic";
  std::fprintf(stderr, "comap train: %s %s, %s, %d environments, %s, up to update %d (scenes: %s)\n",
               resuming ? "resuming" : "new run in", o.run_dir.c_str(), how.c_str(), t.environments, critic.c_str(),
               total, t.scenes.c_str());
  auto trainer = resuming ? training::resume_training(o) : training::start_training(o);
  if (resuming) std::fprintf(stderr, "comap train: from update %d\n", trainer->updates_done());
  std::signal(SIGINT, on_interrupt);
  std::signal(SIGTERM, on_interrupt);
  trainer->run([] {
    if (g_stop) std::fprintf(stderr, "comap train: stopping: checkpoint after this update\n");
    return g_stop.load();
  });
  std::fprintf(stderr, "comap train: %d updates done; checkpoint, model.pt and logs in %s\n", trainer->updates_done(),
               o.run_dir.c_str());
  return 0;
}

namespace {

/// What `file` gained since `offset`, copied to stderr.
void copy_new_lines(const std::string& file, std::streamoff& offset) {
  std::ifstream in(file, std::ios::binary);
  if (!in) return;
  in.seekg(0, std::ios::end);
  const std::streamoff end = in.tellg();
  if (end <= offset) return;
  in.seekg(offset);
  std::string text(static_cast<std::size_t>(end - offset), '\0');
  in.read(text.data(), static_cast<std::streamsize>(text.size()));
  std::fwrite(text.data(), 1, text.size(), stderr);
  offset = end;
}

}  // namespace

int run_train_over_dds(const TrainRequest& request) {
  namespace fs = std::filesystem;
  const bool resuming = !request.resume.empty();
  const fs::path run = resuming ? request.resume : request.out;
  if (!resuming && fs::exists(run / "checkpoint.pt"))
    throw Exception(ErrorCode::kAlreadyExists, "training run '" + run.string() +
                                                   "' has a checkpoint already: resume it (comap train --resume " +
                                                   run.string() + ") or name another directory");
  const fs::path logs = run / "logs";
  fs::create_directories(logs);
  std::vector<std::string> dds = {"--domain", std::to_string(request.domain)};
  if (!request.profile.empty()) dds.insert(dds.end(), {"--profile", request.profile});

  std::vector<std::string> learner = dds;
  learner.insert(learner.end(), {"--min-workers", std::to_string(request.workers)});
  if (resuming) {
    learner.insert(learner.end(), {"--resume", run.string()});
    for (const auto& o : request.overrides) learner.insert(learner.end(), {"--set", o});
  } else {
    const fs::path config = logs / "requested.yaml";  // the effective config, as comap train read it
    std::ofstream(config, std::ios::trunc) << to_yaml(request.config);
    learner.insert(learner.end(), {"--out", run.string(), "--config", config.string()});
    if (!request.init.empty()) learner.insert(learner.end(), {"--init", request.init});
  }
  // The workers share the cores; each steps its episodes and runs the actor on its share.
  const int cores = static_cast<int>(std::max(1U, std::thread::hardware_concurrency()));
  const int threads = std::max(1, cores / request.workers);
  std::vector<ServiceLaunch> workers;
  for (int k = 1; k <= request.workers; ++k) {
    const std::string id = "worker-" + std::to_string(k);
    std::vector<std::string> args = dds;
    args.insert(args.end(), {"--id", id, "--threads", std::to_string(threads)});
    workers.push_back({id, program_dir() + "/comap-rollout", (logs / (id + ".log")).string(), [args] { return args; }});
  }
  std::fprintf(stderr, "comap train: %s %s over DDS on domain %u: comap-trainer and %d comap-rollout worker(s), logs in %s\n",
               resuming ? "resuming" : "new run in", run.c_str(), request.domain, request.workers, logs.c_str());

  Supervisor supervisor(std::move(workers), RestartPolicy{},
                        [](const std::string& line) { std::fprintf(stderr, "comap train: %s\n", line.c_str()); });
  supervisor.start();
  ChildProcess trainer("trainer", program_dir() + "/comap-trainer", learner, (logs / "trainer.log").string());
  std::signal(SIGINT, on_interrupt);
  std::signal(SIGTERM, on_interrupt);
  std::streamoff shown = 0;
  while (trainer.running()) {
    copy_new_lines(trainer.log_path(), shown);
    if (g_stop) {
      std::fprintf(stderr, "comap train: stopping: the learner checkpoints the updates done\n");
      trainer.stop(std::chrono::minutes(5));  // an update under way ends first
      break;
    }
    if (auto why = supervisor.poll()) std::fprintf(stderr, "comap train: %s\n", why->c_str());
    std::this_thread::sleep_for(std::chrono::milliseconds(200));
  }
  copy_new_lines(trainer.log_path(), shown);
  supervisor.stop();
  if (trainer.exit_code() != 0)
    std::fprintf(stderr, "comap train: the learner %s; its log: %s\n", trainer.describe_exit().c_str(),
                 trainer.log_path().c_str());
  return trainer.exit_code();
}

}  // namespace comap::cli
