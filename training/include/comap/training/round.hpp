#pragma once
// The learner's book of one round collected by rollout workers elsewhere:
// which worker runs which episode, what has come back, what is lost. No
// transport here; comap-trainer carries it over DDS.
//
// Slot k of the round goes to the k-th live worker modulo their count, the
// workers taken in the order of their ids, so that no two run one episode.
// An episode counts once, from the worker it was given to, collected with
// the round's policy; one whose worker went silent or timed out is lost and
// the round learns without it.

#include <string>
#include <vector>

#include "comap/training/rollout.hpp"

namespace comap::training {

class RoundBook final {
 public:
  enum class Offer {
    kTaken,      ///< this round's episode, from its worker, with this round's policy
    kStale,      ///< another round's, or another policy's
    kForeign,    ///< a slot the round has not, or given to another worker
    kDuplicate,  ///< in already, or lost already
  };

  /// Round `round`'s `tasks` shared among `workers` (at least one; sorted here).
  RoundBook(int round, std::vector<EpisodeTask> tasks, std::vector<std::string> workers);

  int round() const { return round_; }
  const std::vector<std::string>& workers() const { return workers_; }
  /// The tasks given to `worker`, in slot order.
  std::vector<EpisodeTask> tasks_of(const std::string& worker) const;
  /// The worker slot `slot` went to.
  const std::string& worker_of(int slot) const { return worker_of_[static_cast<std::size_t>(slot)]; }
  const std::vector<EpisodeTask>& tasks() const { return tasks_; }

  /// Whether an episode that says it is `slot` of round `round`, collected by
  /// `worker` with policy `policy_version`, belongs here.
  Offer check(int round, int policy_version, const std::string& worker, int slot) const;
  /// Takes a checked episode (its slot's trace).
  void add(Trace trace);
  /// The open episodes of `worker` are lost (it went silent); returns how many.
  int drop(const std::string& worker);
  /// Every open episode is lost (the round timed out); returns how many.
  int drop_all();

  bool complete() const { return open_ == 0; }
  int open() const { return open_; }
  int lost() const { return lost_; }
  /// The workers with episodes still open.
  std::vector<std::string> waiting_on() const;
  /// The traces that came, in slot order.
  Rollout take();

 private:
  enum class State { kOpen, kIn, kLost };
  int round_;
  std::vector<EpisodeTask> tasks_;
  std::vector<std::string> workers_;
  std::vector<std::string> worker_of_;
  std::vector<State> state_;
  std::vector<Trace> traces_;
  int open_{0}, lost_{0};
};

}  // namespace comap::training
