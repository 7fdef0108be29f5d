#pragma once
// Depth the way depth cameras deliver it, and sensor/depth carries it: whole
// millimetres in a uint16. The simulator rounds its images to millimetres
// with these two functions, so a frame read off DDS holds exactly the floats
// the in-process episode integrates.

#include <algorithm>
#include <cmath>
#include <cstdint>

namespace comap {

/// lround(metres * 1000) clamped to [0, 65535], without a libm call per
/// pixel (it was a twentieth of the simulator's step): for x >= 0,
/// truncating x + 0.5 is lround(x), and in double the sum is exact. NaN and
/// negatives give 0.
inline std::uint16_t depth_to_mm(float metres) {
  const double mm = static_cast<double>(metres * 1000.0f);
  if (!(mm > 0.0)) return 0;
  if (mm >= 65535.0) return 65535;
  return static_cast<std::uint16_t>(mm + 0.5);
}

inline float depth_from_mm(std::uint16_t mm) { return static_cast<float>(mm) * 0.001f; }

/// The depth a millimetre sensor reports for `metres`.
inline float round_depth_to_mm(float metres) { return depth_from_mm(depth_to_mm(metres)); }

}  // namespace comap
