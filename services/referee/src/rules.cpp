#include "comap/referee/rules.hpp"

#include <cmath>
#include <cstdint>
#include <limits>

#include "comap/core/result.hpp"

namespace comap::referee {

int horizon_steps(const EpisodeConfig& config, double explorable_area_m2, int max_steps) {
  if (max_steps < 0)
    throw Exception(ErrorCode::kInvalidArgument, "horizon: max_steps must be >= 0 (0: the config's), got " +
                                                     std::to_string(max_steps));
  if (!std::isfinite(explorable_area_m2) || explorable_area_m2 < 0)
    throw Exception(ErrorCode::kInvalidArgument,
                    "horizon: the explorable area must be finite and >= 0 m², got " + std::to_string(explorable_area_m2));
  if (max_steps > 0) return max_steps;
  const int horizon = config.horizon_steps(explorable_area_m2);
  if (horizon < 1)
    throw Exception(ErrorCode::kInvalidArgument,
                    "horizon: a scene of " + std::to_string(explorable_area_m2) +
                        " m² gets a horizon of " + std::to_string(horizon) +
                        " steps from the config (episode.max_steps, episode.max_steps_large); it must be >= 1");
  return horizon;
}

const char* to_string(Ending ending) {
  switch (ending) {
    case Ending::kRunning: return "running";
    case Ending::kTerminated: return "terminated";
    case Ending::kTruncated: return "truncated";
    case Ending::kStopped: return "stopped";
  }
  return "invalid";
}

Outcome EpisodeRules::judge(int step, const PlannerReport& planner) const {
  if (last_step(step)) return {Ending::kTruncated, kHorizonReason};
  if (planner.done) return {Ending::kTerminated, planner.reason};
  return {};
}

EpisodeSeries::Entry EpisodeSeries::episode(int k) const {
  if (k < 0 || (count > 0 && k >= count))
    throw Exception(ErrorCode::kOutOfRange, "episode series: no episode k = " + std::to_string(k) + " in a series of " +
                                                (count > 0 ? std::to_string(count) : std::string("unbounded")) +
                                                " episodes");
  const std::uint64_t number = std::uint64_t{first_number} + static_cast<std::uint64_t>(k);
  if (number > std::numeric_limits<std::uint32_t>::max())
    throw Exception(ErrorCode::kOutOfRange, "episode series: episode number " + std::to_string(number) +
                                                " (first " + std::to_string(first_number) + " + k " +
                                                std::to_string(k) + ") does not fit 32 bits");
  // The seed wraps like any unsigned sum: a seed is a name, not a quantity.
  return {k, static_cast<std::uint32_t>(number), base_seed + static_cast<std::uint64_t>(k)};
}

bool EpisodeSeries::continues_after(int k, const Outcome& outcome) const {
  (void)episode(k);  // checks k
  if (!outcome.over())
    throw Exception(ErrorCode::kFailedPrecondition,
                    "episode series: episode k = " + std::to_string(k) + " is still running");
  if (outcome.ending == Ending::kStopped) return false;
  return count == 0 || k + 1 < count;
}

EpisodeSeries EpisodeSeries::resumed_at(std::uint32_t number) const {
  if (number < first_number)
    throw Exception(ErrorCode::kOutOfRange, "episode series: cannot resume at episode " + std::to_string(number) +
                                                ", before its first, " + std::to_string(first_number));
  const std::uint32_t skipped = number - first_number;
  EpisodeSeries rest{base_seed + skipped, number, count};
  if (count > 0) rest.count = skipped >= static_cast<std::uint32_t>(count) ? 1 : count - static_cast<int>(skipped);
  return rest;
}

}  // namespace comap::referee
