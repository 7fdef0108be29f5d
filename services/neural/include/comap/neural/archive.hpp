#pragma once
// libtorch archives on disk with comap's errors: the model file and the
// trainer's checkpoint are both written through a temporary file renamed into
// place (a crash never leaves half a file under the name) and read with one
// message naming the file for a missing or unreadable one.

#include <torch/serialize/input-archive.h>
#include <torch/serialize/output-archive.h>

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

namespace comap::neural {

/// Writes `archive` to `file`. `what` names it in the error, e.g. "model
/// file 'a.pt'". Throws comap::Exception (kIoError).
void save_archive(torch::serialize::OutputArchive& archive, const std::filesystem::path& file, const std::string& what);

/// Reads `file`. Throws comap::Exception naming it as `what`: kNotFound
/// ("does not exist; expected <expected>") for no such file, kParseError
/// ("is not a readable <kind> ...") for one libtorch cannot read.
torch::serialize::InputArchive load_archive(const std::filesystem::path& file, const std::string& what,
                                            const std::string& expected, const std::string& kind);

/// load_archive of an archive in memory (a model file sent on train/policy).
torch::serialize::InputArchive load_archive(const std::vector<std::uint8_t>& bytes, const std::string& what,
                                            const std::string& kind);
/// The first line of a libtorch error (the rest is its C++ context).
std::string first_line(const std::string& message);

}  // namespace comap::neural
