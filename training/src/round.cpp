#include "comap/training/round.hpp"

#include <algorithm>

#include "comap/core/result.hpp"

namespace comap::training {

RoundBook::RoundBook(int round, std::vector<EpisodeTask> tasks, std::vector<std::string> workers)
    : round_(round), tasks_(std::move(tasks)), workers_(std::move(workers)) {
  if (workers_.empty()) throw Exception(ErrorCode::kInvalidArgument, "a round needs at least one worker");
  std::sort(workers_.begin(), workers_.end());
  workers_.erase(std::unique(workers_.begin(), workers_.end()), workers_.end());
  for (std::size_t k = 0; k < tasks_.size(); ++k) {
    if (tasks_[k].slot != static_cast<int>(k))
      throw Exception(ErrorCode::kInvalidArgument, "round " + std::to_string(round) + ": task " + std::to_string(k) +
                                                       " has slot " + std::to_string(tasks_[k].slot));
    worker_of_.push_back(workers_[k % workers_.size()]);
  }
  state_.assign(tasks_.size(), State::kOpen);
  traces_.resize(tasks_.size());
  open_ = static_cast<int>(tasks_.size());
}

std::vector<EpisodeTask> RoundBook::tasks_of(const std::string& worker) const {
  std::vector<EpisodeTask> out;
  for (std::size_t k = 0; k < tasks_.size(); ++k)
    if (worker_of_[k] == worker) out.push_back(tasks_[k]);
  return out;
}

RoundBook::Offer RoundBook::check(int round, int policy_version, const std::string& worker, int slot) const {
  if (round != round_ || policy_version != round_) return Offer::kStale;
  if (slot < 0 || slot >= static_cast<int>(tasks_.size()) || worker_of_[static_cast<std::size_t>(slot)] != worker)
    return Offer::kForeign;
  if (state_[static_cast<std::size_t>(slot)] != State::kOpen) return Offer::kDuplicate;
  return Offer::kTaken;
}

void RoundBook::add(Trace trace) {
  const auto k = static_cast<std::size_t>(trace.slot);
  if (trace.slot < 0 || k >= state_.size() || state_[k] != State::kOpen)
    throw Exception(ErrorCode::kFailedPrecondition, "round " + std::to_string(round_) + ": slot " +
                                                        std::to_string(trace.slot) + " is not open");
  state_[k] = State::kIn;
  traces_[k] = std::move(trace);
  --open_;
}

int RoundBook::drop(const std::string& worker) {
  int n = 0;
  for (std::size_t k = 0; k < state_.size(); ++k)
    if (state_[k] == State::kOpen && worker_of_[k] == worker) state_[k] = State::kLost, ++n;
  open_ -= n;
  lost_ += n;
  return n;
}

int RoundBook::drop_all() {
  int n = 0;
  for (const auto& w : waiting_on()) n += drop(w);
  return n;
}

std::vector<std::string> RoundBook::waiting_on() const {
  std::vector<std::string> out;
  for (std::size_t k = 0; k < state_.size(); ++k)
    if (state_[k] == State::kOpen && std::find(out.begin(), out.end(), worker_of_[k]) == out.end())
      out.push_back(worker_of_[k]);
  return out;
}

Rollout RoundBook::take() {
  Rollout r;
  for (std::size_t k = 0; k < state_.size(); ++k)
    if (state_[k] == State::kIn) r.traces.push_back(std::move(traces_[k]));
  return r;
}

}  // namespace comap::training
