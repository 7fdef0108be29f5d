#include "train.hpp"

#include <unistd.h>

#include <atomic>
#include <csignal>
#include <cstdio>
#include <filesystem>

#include "comap/core/result.hpp"
#include "comap/training/trainer.hpp"

namespace comap::cli {

namespace {

std::atomic<bool> g_stop{false};
void on_interrupt(int) { g_stop = true; }

std::string duration(double s) {
  char buf[32];
  const long t = static_cast<long>(s);
  if (t >= 3600) std::snprintf(buf, sizeof buf, "%ldh%02ldm", t / 3600, t / 60 % 60);
  else std::snprintf(buf, sizeof buf, "%ldm%02lds", t / 60, t % 60);
  return buf;
}

/// A resumed run keeps its config: its results would mean nothing otherwise.
/// Only how long it goes on and how often it checkpoints may change.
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
                    "comap train --resume " + dir.string() +
                        ": a resumed run keeps the config in its config.yaml; --set may change only training.updates, "
                        "training.checkpoint_every and log.level");
  return c;
}

}  // namespace

int run_train(const TrainRequest& request) {
  training::TrainerOptions o;
  const bool resuming = !request.resume.empty();
  o.run_dir = resuming ? request.resume : request.out;
  o.config = resuming ? resumed_config(o.run_dir, request.overrides) : request.config;
  o.warm_start = request.init;
  const int total = o.config.training.updates;
  o.on_update = [total](const training::UpdateRecord& r) {
    const double per_update = r.wall_s / r.update;
    std::fprintf(stderr,
                 "update %d/%d | %d episodes, %lld steps, %d decisions | return %+.3f, coverage %.1f %%, %.0f steps%s | "
                 "entropy %.3f, kl %+.4f, explained variance %+.2f | rollout %.1f s (forward %.1f s), update %.1f s | "
                 "%.0f steps/s | eta %s\n",
                 r.update, total, r.episodes, static_cast<long long>(r.env_steps), r.decisions, r.episode_return,
                 r.coverage_pct, r.steps, r.truncated ? (" (" + std::to_string(r.truncated) + " cut)").c_str() : "",
                 r.entropy, r.approx_kl, r.explained_variance, r.rollout_s, r.forward_s, r.update_s,
                 r.env_steps / (r.rollout_s + r.update_s), duration(per_update * std::max(0, total - r.update)).c_str());
  };
  std::fprintf(stderr, "comap train: %s %s, %d environments, %s critic, up to update %d (scenes: %s)\n",
               resuming ? "resuming" : "new run in", o.run_dir.c_str(), o.config.training.environments,
               o.config.training.critic.c_str(), total, o.config.training.scenes.c_str());
  auto trainer = resuming ? training::Trainer::resume(o) : training::Trainer::start(o);
  if (resuming) {
    std::FILE* f = std::fopen((o.run_dir / "config.yaml").c_str(), "w");
    if (f) {
      std::fputs(to_yaml(o.config).c_str(), f);
      std::fclose(f);
    }
    std::fprintf(stderr, "comap train: from update %d\n", trainer->updates_done());
  }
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

}  // namespace comap::cli
