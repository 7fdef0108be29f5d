#pragma once
// Where comap's own files are at run time: an installed tree keeps them under
// <prefix>/share/comap beside <prefix>/bin (cmake --install), a build tree
// in the sources. Programs look beside themselves first, so an installed
// comap never reads the tree it was built from.

#include <filesystem>
#include <string>
#include <vector>

namespace comap {

/// The directory of the running program (from /proc/self/exe); empty if unknown.
std::filesystem::path program_directory();

/// The places a file comap installs under share/comap (`relative`, e.g.
/// "profiles/loopback.xml") is looked for, in order: beside the running
/// program (<bin>/../share/comap/<relative>), then `in_sources` (where the
/// build tree's programs find it).
std::vector<std::filesystem::path> shared_file_places(const std::string& relative,
                                                      const std::filesystem::path& in_sources);

/// The first of shared_file_places that exists; empty if none does.
std::filesystem::path find_shared_file(const std::string& relative, const std::filesystem::path& in_sources);

}  // namespace comap
