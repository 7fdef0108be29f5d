#include "comap/neural/model_file.hpp"

#include "comap/core/result.hpp"
#include "comap/neural/archive.hpp"

namespace comap::neural {

namespace {

constexpr const char* kFormatKey = "comap_format";
constexpr const char* kVersionKey = "comap_format_version";
constexpr const char* kArchitectureKey = "comap_architecture";

std::string quoted(const std::filesystem::path& file) { return "model file '" + file.string() + "'"; }

torch::serialize::InputArchive open_archive(const std::filesystem::path& file) {
  return load_archive(file, quoted(file), "an actor model written by comap (save_actor)", "model archive");
}

ModelFileHeader header_of(torch::serialize::InputArchive& archive, const std::string& what) {
  c10::IValue format, version, architecture;
  if (!archive.try_read(kFormatKey, format) || !format.isString() || format.toStringRef() != kModelFormat ||
      !archive.try_read(kVersionKey, version) || !version.isInt() || !archive.try_read(kArchitectureKey, architecture) ||
      !architecture.isString())
    throw Exception(ErrorCode::kParseError, what + " has no comap model header; expected format '" +
                                                std::string(kModelFormat) + "' with a format version and an architecture");
  return {format.toStringRef(), version.toInt(), architecture.toStringRef()};
}

/// The header, with this build's format version.
ModelFileHeader checked_header(torch::serialize::InputArchive& archive, const std::string& what) {
  ModelFileHeader header = header_of(archive, what);
  if (header.format_version != kModelFormatVersion)
    throw Exception(ErrorCode::kInvalidArgument, what + " has format version " + std::to_string(header.format_version) +
                                                     ", expected " + std::to_string(kModelFormatVersion));
  return header;
}

/// A new actor of `config` with the archive's weights.
Actor weights_of(const ActorConfig& config, torch::serialize::InputArchive& archive, const std::string& what) {
  Actor fresh(config);
  try {
    fresh->load(archive);
  } catch (const c10::Error& e) {
    throw Exception(ErrorCode::kParseError, what + ": its weights do not fit architecture '" + config.architecture() +
                                                "': " + first_line(e.what_without_backtrace()));
  }
  return fresh;
}

/// load_actor's checks and copy, for a model read from anywhere (`what` names it).
void load_actor_from(Actor& actor, torch::serialize::InputArchive& archive, const std::string& what) {
  const ModelFileHeader header = checked_header(archive, what);
  const std::string expected = actor->config().architecture();
  if (header.architecture != expected)
    throw Exception(ErrorCode::kInvalidArgument,
                    what + " holds architecture '" + header.architecture + "', expected '" + expected + "'");
  // Into a fresh actor first, so that a failure leaves `actor` as it was.
  const Actor fresh = weights_of(actor->config(), archive, what);
  torch::NoGradGuard no_grad;
  const auto source = fresh->named_parameters();
  for (auto& p : actor->named_parameters()) p.value().copy_(source[p.key()]);
}

Actor read_actor_from(torch::serialize::InputArchive& archive, const std::string& what) {
  const ModelFileHeader header = checked_header(archive, what);
  return weights_of(ActorConfig::from_architecture(header.architecture, what), archive, what);
}

}  // namespace

void save_actor(const Actor& actor, const std::filesystem::path& file) {
  torch::serialize::OutputArchive archive;
  archive.write(kFormatKey, c10::IValue(std::string(kModelFormat)));
  archive.write(kVersionKey, c10::IValue(kModelFormatVersion));
  archive.write(kArchitectureKey, c10::IValue(actor->config().architecture()));
  actor->save(archive);
  save_archive(archive, file, quoted(file));
}

std::vector<std::uint8_t> model_bytes(const Actor& actor) {
  torch::serialize::OutputArchive archive;
  archive.write(kFormatKey, c10::IValue(std::string(kModelFormat)));
  archive.write(kVersionKey, c10::IValue(kModelFormatVersion));
  archive.write(kArchitectureKey, c10::IValue(actor->config().architecture()));
  actor->save(archive);
  std::vector<std::uint8_t> bytes;
  archive.save_to([&bytes](const void* data, std::size_t n) {
    const auto* p = static_cast<const std::uint8_t*>(data);
    bytes.insert(bytes.end(), p, p + n);
    return n;
  });
  return bytes;
}

ModelFileHeader read_model_header(const std::filesystem::path& file) {
  auto archive = open_archive(file);
  return header_of(archive, quoted(file));
}

void load_actor(Actor& actor, const std::filesystem::path& file) {
  auto archive = open_archive(file);
  load_actor_from(actor, archive, quoted(file));
}

void load_actor(Actor& actor, const std::vector<std::uint8_t>& model_file, const std::string& what) {
  auto archive = load_archive(model_file, what, "model archive");
  load_actor_from(actor, archive, what);
}

Actor read_actor(const std::filesystem::path& file) {
  auto archive = open_archive(file);
  return read_actor_from(archive, quoted(file));
}

Actor read_actor(const std::vector<std::uint8_t>& model_file, const std::string& what) {
  auto archive = load_archive(model_file, what, "model archive");
  return read_actor_from(archive, what);
}

}  // namespace comap::neural
