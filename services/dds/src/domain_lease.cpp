#include "comap/dds/domain_lease.hpp"

#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include <filesystem>
#include <random>
#include <string>
#include <utility>

namespace comap::dds {

std::optional<DomainLease> DomainLease::acquire(std::uint32_t first, std::uint32_t last) {
  const std::uint32_t count = last - first + 1;
  const std::uint32_t start = std::random_device{}() % count;
  const auto dir = std::filesystem::temp_directory_path();
  for (std::uint32_t i = 0; i < count; ++i) {
    const std::uint32_t domain = first + (start + i) % count;
    const std::string path = (dir / ("comap-dds-domain-" + std::to_string(domain) + ".lock")).string();
    const int fd = ::open(path.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0666);
    if (fd < 0) continue;
    if (::flock(fd, LOCK_EX | LOCK_NB) == 0) return DomainLease(domain, fd);
    ::close(fd);
  }
  return std::nullopt;
}

DomainLease::DomainLease(DomainLease&& other) noexcept : domain_(other.domain_), fd_(std::exchange(other.fd_, -1)) {}

DomainLease& DomainLease::operator=(DomainLease&& other) noexcept {
  if (this != &other) {
    if (fd_ >= 0) ::close(fd_);
    domain_ = other.domain_;
    fd_ = std::exchange(other.fd_, -1);
  }
  return *this;
}

DomainLease::~DomainLease() {
  if (fd_ >= 0) ::close(fd_);  // closing the last descriptor drops the lock
}

}  // namespace comap::dds
