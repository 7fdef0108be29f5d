#pragma once
// Depth the way depth cameras deliver it, and sensor/depth carries it: whole
// millimetres in a uint16. The simulator rounds its images to millimetres
// with these two functions, so a frame read off DDS holds exactly the floats
// the in-process episode integrates.

#include <algorithm>
#include <cmath>
#include <cstdint>

namespace comap {

inline std::uint16_t depth_to_mm(float metres) {
  return static_cast<std::uint16_t>(std::clamp(std::lround(metres * 1000.0f), 0L, 65535L));
}

inline float depth_from_mm(std::uint16_t mm) { return static_cast<float>(mm) * 0.001f; }

/// The depth a millimetre sensor reports for `metres`.
inline float round_depth_to_mm(float metres) { return depth_from_mm(depth_to_mm(metres)); }

}  // namespace comap
