#include "comap/core/version.hpp"

#include "build_info.hpp"

namespace comap {

const char* version() { return COMAP_VERSION; }

const char* git_commit() { return COMAP_GIT_COMMIT; }

std::string version_line(const std::string& program) {
  return program + " " + version() + " (commit " + git_commit() + ")";
}

}  // namespace comap
