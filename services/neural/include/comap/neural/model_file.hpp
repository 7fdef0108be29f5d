#pragma once
// The actor's model file: its weights with the architecture name
// (ActorConfig::architecture()) and a format version, in libtorch's archive
// format. Loading checks both before touching the weights.

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "comap/neural/network.hpp"

namespace comap::neural {

/// What the header of a model file names.
inline constexpr const char* kModelFormat = "comap.neural.actor";
inline constexpr std::int64_t kModelFormatVersion = 1;

struct ModelFileHeader {
  std::string format;
  std::int64_t format_version{0};
  std::string architecture;
};

/// Writes the actor to `file` (through a temporary file renamed into place,
/// so a crash never leaves half a model under the name). Throws
/// comap::Exception (kIoError) naming the file when it cannot be written.
void save_actor(const Actor& actor, const std::filesystem::path& file);

/// The bytes save_actor writes (for train/policy).
std::vector<std::uint8_t> model_bytes(const Actor& actor);

/// Reads the header of `file`. Throws comap::Exception naming the file and
/// what was expected: kNotFound (no such file), kParseError (truncated or not
/// a libtorch archive, or no comap header).
ModelFileHeader read_model_header(const std::filesystem::path& file);

/// Loads `file` into `actor`, whose config says which architecture is
/// expected. Throws comap::Exception naming the file and what was expected
/// for a missing file (kNotFound), a truncated or foreign file (kParseError),
/// another format version or architecture (kInvalidArgument), or weights that
/// do not fit (kParseError). The actor is unchanged unless loading succeeds.
void load_actor(Actor& actor, const std::filesystem::path& file);
/// load_actor of a model file's bytes (as train/policy carries them), with
/// the same checks and errors; `what` names the data in them, e.g.
/// "train/policy version 3".
void load_actor(Actor& actor, const std::vector<std::uint8_t>& model_file, const std::string& what);

/// A new actor of the architecture the model file names (the method or an
/// ablation: ActorConfig::from_architecture) with its weights, for whoever
/// serves any policy (a planner, a rollout worker). The errors of
/// load_actor, and kInvalidArgument for an architecture this build does not know.
Actor read_actor(const std::filesystem::path& file);
Actor read_actor(const std::vector<std::uint8_t>& model_file, const std::string& what);

}  // namespace comap::neural
