#pragma once
// A DDS domain id held by this process alone among the processes of this
// machine that lease theirs here (demos, tests, benchmarks): two runs drawn
// at random into one domain would read each other's ticks and frames. The
// lease is an flock on a file per domain in the temporary directory; the
// kernel drops it when the process ends, however it ends.

#include <cstdint>
#include <optional>

namespace comap::dds {

class DomainLease final {
 public:
  /// A free domain in [first, last], tried from a random one on; nullopt when
  /// every one is held.
  static std::optional<DomainLease> acquire(std::uint32_t first, std::uint32_t last);

  DomainLease(DomainLease&& other) noexcept;
  DomainLease& operator=(DomainLease&& other) noexcept;
  DomainLease(const DomainLease&) = delete;
  DomainLease& operator=(const DomainLease&) = delete;
  ~DomainLease();

  std::uint32_t domain() const { return domain_; }

 private:
  DomainLease(std::uint32_t domain, int fd) : domain_(domain), fd_(fd) {}
  std::uint32_t domain_;
  int fd_;
};

}  // namespace comap::dds
