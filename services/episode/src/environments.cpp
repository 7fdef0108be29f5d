#include "comap/episode/environments.hpp"

#include <algorithm>
#include <exception>

namespace comap::episode {

Environments::Environments(const Scene& scene, const EpisodeOptions& options, const std::vector<std::uint64_t>& seeds,
                           int threads) {
  if (seeds.empty()) throw Exception(ErrorCode::kInvalidArgument, "environments: no seeds, so no episodes");
  EpisodeOptions o = options;
  o.config.sim.threads = 1;
  if (!o.planner) o.planner = planning::make_global_planner(o.global_planner, o.config);  // one for all
  for (std::uint64_t seed : seeds) {
    o.config.seed = seed;
    episodes_.push_back(std::make_unique<Episode>(scene, o));
  }
  const int cores = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  const int n = std::min<int>(threads > 0 ? threads : cores, static_cast<int>(seeds.size()));
  for (int i = 1; i < n; ++i) workers_.emplace_back([this] { work(); });  // the caller is the n-th
}

Environments::~Environments() {
  {
    std::lock_guard lock(mutex_);
    stopping_ = true;
  }
  wake_.notify_all();
  for (auto& w : workers_) w.join();
}

void Environments::work() {
  std::uint64_t seen = 0;
  for (;;) {
    std::unique_lock lock(mutex_);
    wake_.wait(lock, [&] { return stopping_ || round_ != seen; });
    if (stopping_) return;
    seen = round_;
    ++running_;
    while (next_ < episodes_.size()) {
      const std::size_t i = next_++;
      lock.unlock();
      (*job_)(i);
      lock.lock();
    }
    if (--running_ == 0) finished_.notify_all();
  }
}

void Environments::for_each_episode(const std::function<void(std::size_t)>& job) {
  std::exception_ptr failure;
  std::mutex failure_mutex;
  const std::function<void(std::size_t)> guarded = [&](std::size_t i) {
    try {
      job(i);
    } catch (...) {
      std::lock_guard lock(failure_mutex);
      if (!failure) failure = std::current_exception();
    }
  };
  std::unique_lock lock(mutex_);
  job_ = &guarded;
  next_ = 0;
  ++round_;
  wake_.notify_all();
  while (next_ < episodes_.size()) {
    const std::size_t i = next_++;
    lock.unlock();
    guarded(i);
    lock.lock();
  }
  // A worker that has not woken for this round yet finds nothing left to take.
  finished_.wait(lock, [&] { return running_ == 0; });
  job_ = nullptr;
  lock.unlock();
  if (failure) std::rethrow_exception(failure);
}

std::vector<const Decision*> Environments::step_until_decisions() {
  decisions_.assign(episodes_.size(), nullptr);
  for_each_episode([&](std::size_t i) { decisions_[i] = &episodes_[i]->step_until_decision(); });
  return decisions_;
}

Result<void> Environments::plan_with(const planning::GlobalPlanner& planner) {
  std::vector<const planning::PlanningInput*> inputs;
  std::vector<std::size_t> waiting, first;  // the episodes waiting, where each one's inputs begin
  for (std::size_t i = 0; i < decisions_.size(); ++i) {
    if (!decisions_[i] || !decisions_[i]->waiting()) continue;
    waiting.push_back(i);
    first.push_back(inputs.size());
    for (const auto* in : decisions_[i]->inputs()) inputs.push_back(in);
  }
  if (inputs.empty()) return {};
  first.push_back(inputs.size());
  const std::vector<planning::Assignment> plans = planner.plan_all(inputs);
  if (plans.size() != inputs.size())
    return make_error(ErrorCode::kInternal, "planner '" + planner.name() + "' gave " + std::to_string(plans.size()) +
                                                " plans for " + std::to_string(inputs.size()) + " inputs");
  for (std::size_t k = 0; k < waiting.size(); ++k) {
    decisions_[waiting[k]] = nullptr;  // apply() frees the inputs it points into
    const std::vector<planning::Assignment> mine(plans.begin() + first[k], plans.begin() + first[k + 1]);
    if (auto ok = episodes_[waiting[k]]->apply(joined(mine)); !ok) return ok.error();
  }
  return {};
}

std::vector<EpisodeResult> Environments::run(const planning::GlobalPlanner& planner) {
  for (;;) {
    const auto decisions = step_until_decisions();
    if (std::all_of(decisions.begin(), decisions.end(), [](const Decision* d) { return !d->waiting(); })) break;
    plan_with(planner).value();
  }
  std::vector<EpisodeResult> results;
  for (const auto& e : episodes_) results.push_back(e->result());
  return results;
}

}  // namespace comap::episode
