#pragma once
// Small helpers shared by the table-printing benchmarks.

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <ctime>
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

/// The CPU time of the process (all its threads) in seconds. On a machine
/// that other jobs share, wall time also counts their time slices; CPU time
/// counts only this work.
inline double cpu_seconds() {
  timespec ts{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + static_cast<double>(ts.tv_nsec) * 1e-9;
}

inline double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

/// Runs `f` `repeats` times and returns the median CPU time (cpu_seconds) in seconds.
inline double median_cpu_seconds(int repeats, const std::function<void()>& f) {
  std::vector<double> t;
  for (int i = 0; i < repeats; ++i) {
    const double t0 = cpu_seconds();
    f();
    t.push_back(cpu_seconds() - t0);
  }
  return median(std::move(t));
}

inline std::string fmt(const char* format, double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, format, v);
  return buf;
}

}  // namespace comap::bench
