#include "comap/core/paths.hpp"

#include <system_error>

namespace comap {

std::filesystem::path program_directory() {
  std::error_code ec;
  const auto exe = std::filesystem::read_symlink("/proc/self/exe", ec);
  return ec ? std::filesystem::path{} : exe.parent_path();
}

std::vector<std::filesystem::path> shared_file_places(const std::string& relative,
                                                      const std::filesystem::path& in_sources) {
  std::vector<std::filesystem::path> places;
  if (const auto bin = program_directory(); !bin.empty()) places.push_back(bin.parent_path() / "share" / "comap" / relative);
  if (!in_sources.empty()) places.push_back(in_sources);
  return places;
}

std::filesystem::path find_shared_file(const std::string& relative, const std::filesystem::path& in_sources) {
  std::error_code ec;
  for (const auto& p : shared_file_places(relative, in_sources))
    if (std::filesystem::is_regular_file(p, ec)) return p;
  return {};
}

}  // namespace comap
