#pragma once
// The rules of an episode, one implementation for the in-process episode
// (comap::episode) and the simulator service (comap-sim): how long it lasts,
// how it ends, and how consecutive episodes are numbered and seeded.

#include <cstdint>
#include <string>

#include "comap/core/config.hpp"

namespace comap::referee {

/// The reason an episode that ran out of time gives (sim/episode, results.json).
inline constexpr const char* kHorizonReason = "horizon";
/// The reason the global planner gives when no robot can reach a frontier.
inline constexpr const char* kNoReachableFrontierReason = "no_reachable_frontier";
/// The reason of an episode interrupted from outside (a signal to the simulator).
inline constexpr const char* kStoppedReason = "stopped";

/// The horizon in steps for a scene of this explorable area:
/// EpisodeConfig::horizon_steps (max_steps, or max_steps_large for scenes
/// over large_scene_m2; paper 5.1: 5000 and 10000 steps, 300 m²), which
/// `max_steps` > 0 replaces (--max-steps).
/// Throws comap::Exception for a negative `max_steps`, a negative or
/// non-finite area, or a config horizon below 1.
int horizon_steps(const EpisodeConfig& config, double explorable_area_m2, int max_steps = 0);

/// How an episode stands. Terminated: the task is over (the planner found no
/// frontier any robot can reach); truncated: its time ran out (the horizon);
/// stopped: it was interrupted. The names follow the learning convention
/// (terminated vs truncated decide whether a value is bootstrapped).
enum class Ending { kRunning, kTerminated, kTruncated, kStopped };

/// "running", "terminated", "truncated", "stopped".
const char* to_string(Ending ending);

struct Outcome {
  Ending ending{Ending::kRunning};
  /// Why it ended, as results and sim/episode report it: kHorizonReason, the
  /// planner's reason (kNoReachableFrontierReason), kStoppedReason; empty while running.
  std::string reason;

  bool over() const { return ending != Ending::kRunning; }
  bool terminated() const { return ending == Ending::kTerminated; }
  bool truncated() const { return ending == Ending::kTruncated; }
  friend bool operator==(const Outcome&, const Outcome&) = default;
};

/// What the global planner said at a step: done when no robot can reach a frontier.
struct PlannerReport {
  bool done{false};
  std::string reason;  ///< its words, passed on as the outcome's reason
};

/// The rules of one episode once its horizon is known.
struct EpisodeRules {
  int horizon{0};  ///< steps; the observation of step `horizon` is the last one

  /// The rules for a scene (horizon_steps above).
  static EpisodeRules for_scene(const EpisodeConfig& config, double explorable_area_m2, int max_steps = 0) {
    return {horizon_steps(config, explorable_area_m2, max_steps)};
  }

  /// Whether the observation of `step` (steps taken so far) is the last one:
  /// no action follows it, so nothing but its map is waited for.
  bool last_step(int step) const { return step >= horizon; }

  /// The episode after `step` steps, with the planner's report of that step:
  /// truncated at the horizon (the planner is not asked then: its report
  /// does not count), else terminated when the planner is done, else running.
  Outcome judge(int step, const PlannerReport& planner = {}) const;
};

/// Consecutive episodes on one scene: episode k (k = 0, 1, ...) has seed
/// base_seed + k and number first_number + k, so that any one of them can be
/// run again alone (`--seed base+k --episode first+k`).
struct EpisodeSeries {
  std::uint64_t base_seed{1};
  std::uint32_t first_number{0};
  int count{1};  ///< episodes in all; 0: no end (until stopped)

  struct Entry {
    int k{0};
    std::uint32_t number{0};
    std::uint64_t seed{0};
    friend bool operator==(const Entry&, const Entry&) = default;
  };

  /// Episode k. Throws comap::Exception for k < 0, k >= count (count > 0),
  /// or a number past 2^32 - 1 (the wire carries 32 bits).
  Entry episode(int k) const;

  /// Whether another episode follows episode k, which ended with `outcome`:
  /// not after a stop, not after the last one. Throws for a k out of the series
  /// or an outcome still running.
  bool continues_after(int k, const Outcome& outcome) const;

  /// The rest of the series from episode number `number` on (a restarted
  /// simulator cannot go on with the episode it lost and starts the next
  /// one): the same seeds and numbers as the series would have given them,
  /// and at least that one episode even where the series had ended.
  /// Throws for a number before first_number.
  EpisodeSeries resumed_at(std::uint32_t number) const;
};

}  // namespace comap::referee
