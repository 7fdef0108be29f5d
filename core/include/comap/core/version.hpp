#pragma once
// What a program answers to --version: the project's version and the git
// commit it was built from ("unknown" for a build outside a git checkout,
// e.g. from a tarball). Both are fixed when CMake configures; a commit or a
// checkout makes the next build configure again.

#include <string>

namespace comap {

/// The project version, e.g. "0.1.0".
const char* version();
/// The full commit hash, or "unknown".
const char* git_commit();
/// "<program> <version> (commit <hash>)", the line every comap program prints for --version.
std::string version_line(const std::string& program);

}  // namespace comap
