#pragma once
// One collected episode (a Trace) as bytes, for train/experience: a versioned
// payload, deflated (zlib). Most of a sample is its critic input, six 0/1
// channels of 120 x 120 mostly empty cells: 86 kB raw, a few kB deflated.
//
// Layout (little-endian): "CMXP", u32 format version, u64 raw size, then the
// deflated body: slot, the episode's outcome, the samples (graph, actions,
// teacher actions, log-probability, channels), the rewards, their periods, the bootstrap channels if any.

#include <cstdint>
#include <string>
#include <vector>

#include "comap/training/rollout.hpp"

namespace comap::training {

/// 2: a sample carries the teacher's actions (none without a teacher).
/// 3: each reward comes with its period (Trace::periods).
inline constexpr std::uint32_t kExperienceFormatVersion = 3;

std::vector<std::uint8_t> encode_trace(const Trace& trace);

/// The trace in `payload`. Throws comap::Exception (kParseError) naming
/// `what` (e.g. "train/experience from worker w1, round 3, slot 2") and what
/// is wrong: another format or version, a truncated or corrupt body, counts
/// beyond the observation's bounds, a graph that fails neural::validate, an
/// action outside its robot's row, a channel value other than 0 and 1, a
/// non-finite number.
Trace decode_trace(const std::vector<std::uint8_t>& payload, const std::string& what);

}  // namespace comap::training
