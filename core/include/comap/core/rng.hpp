#pragma once
// Seeded randomness. Every random choice in comap draws from an Rng built
// from the run's seed, so the same seed gives the same run on every machine:
// the generator (xoshiro256**) and the distributions are comap's own, not the
// standard library's, whose distributions differ between implementations.

#include <cstdint>
#include <limits>

namespace comap {

class Rng {
 public:
  using result_type = std::uint64_t;

  explicit Rng(std::uint64_t seed = 0);

  /// An independent stream derived from this generator's seed and `stream`
  /// (a robot index, a scene index, ...); does not advance this generator.
  Rng fork(std::uint64_t stream) const;

  std::uint64_t next_u64();
  result_type operator()() { return next_u64(); }
  static constexpr result_type min() { return 0; }
  static constexpr result_type max() { return std::numeric_limits<result_type>::max(); }

  /// Uniform in [0, 1).
  double uniform();
  /// Uniform in [lo, hi).
  double uniform(double lo, double hi) { return lo + (hi - lo) * uniform(); }
  /// Uniform integer in [lo, hi], both inclusive; requires lo <= hi.
  std::int64_t uniform_int(std::int64_t lo, std::int64_t hi);
  /// Gaussian (Box-Muller).
  double normal(double mean = 0.0, double stddev = 1.0);
  bool bernoulli(double p) { return uniform() < p; }

  std::uint64_t seed() const { return seed_; }

 private:
  std::uint64_t seed_;
  std::uint64_t s_[4];
};

}  // namespace comap
