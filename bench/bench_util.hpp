#pragma once
// Small helpers shared by the table-printing benchmarks.

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <functional>
#include <string>
#include <vector>

#include "comap/sim/scene_generator.hpp"

namespace comap::bench {

/// The procedural scene of a "preset:seed" spec (seed 0 when none is given).
inline Scene scene_of(const std::string& spec) {
  const auto colon = spec.find(':');
  return sim::generate_scene(spec.substr(0, colon), colon == std::string::npos ? 0 : std::stoull(spec.substr(colon + 1)));
}

/// Runs `f` `repeats` times and returns the median wall time in seconds.
inline double median_seconds(int repeats, const std::function<void()>& f) {
  std::vector<double> t;
  for (int i = 0; i < repeats; ++i) {
    const auto t0 = std::chrono::steady_clock::now();
    f();
    t.push_back(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
  }
  std::sort(t.begin(), t.end());
  return t[t.size() / 2];
}

inline std::string fmt(const char* format, double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, format, v);
  return buf;
}

}  // namespace comap::bench
