#pragma once
// K episodes stepped side by side, for training: each episode runs on one
// thread of a pool sized to the cores (single-threaded inside: rendering and
// physics), and the decisions of all of them are gathered so that one
// batched forward pass of a policy serves them all.
//
// Deterministic: an episode's run depends only on its seed and the goals it
// is given, never on which thread stepped it or when, so K episodes stepped
// here give the trajectories the same seeds give stepped one by one.

#include <condition_variable>
#include <cstdint>
#include <functional>
#include <memory>
#include <mutex>
#include <thread>
#include <vector>

#include "comap/episode/episode.hpp"

namespace comap::episode {

class Environments final {
 public:
  /// One episode per seed on this scene; config.sim.threads is set to 1 in
  /// each (the parallelism is across episodes). `threads` 0: one per core,
  /// at most one per episode.
  Environments(const Scene& scene, const EpisodeOptions& options, const std::vector<std::uint64_t>& seeds,
               int threads = 0);
  ~Environments();
  Environments(const Environments&) = delete;
  Environments& operator=(const Environments&) = delete;

  std::size_t size() const { return episodes_.size(); }
  Episode& operator[](std::size_t i) { return *episodes_[i]; }
  const Episode& operator[](std::size_t i) const { return *episodes_[i]; }
  int threads() const { return static_cast<int>(workers_.size()) + 1; }

  /// Every episode steps (in parallel) until its next decision; one per
  /// episode, in episode order. An episode that is over gives its closing
  /// decision, then empty ones.
  std::vector<const Decision*> step_until_decisions();
  /// The goals for every decision waiting for a plan, from one call of
  /// planner.plan_all over all their inputs (a decentralised decision has
  /// one per robot whose plan is due): one batched forward for a learned planner.
  Result<void> plan_with(const planning::GlobalPlanner& planner);
  /// Every episode to its end with this planner; their results in order.
  std::vector<EpisodeResult> run(const planning::GlobalPlanner& planner);

 private:
  /// Runs job(i) for every episode i on the pool and the calling thread.
  void for_each_episode(const std::function<void(std::size_t)>& job);
  void work();

  std::vector<std::unique_ptr<Episode>> episodes_;
  std::vector<const Decision*> decisions_;
  std::vector<std::thread> workers_;
  std::mutex mutex_;
  std::condition_variable wake_, finished_;
  const std::function<void(std::size_t)>* job_{nullptr};
  std::size_t next_{0};      // the next episode to hand out this round
  std::size_t running_{0};   // workers inside a round
  std::uint64_t round_{0};
  bool stopping_{false};
};

}  // namespace comap::episode
