#include "comap/neural/model_file.hpp"

#include <torch/serialize/input-archive.h>
#include <torch/serialize/output-archive.h>

#include <system_error>

#include "comap/core/result.hpp"

namespace comap::neural {

namespace {

constexpr const char* kFormatKey = "comap_format";
constexpr const char* kVersionKey = "comap_format_version";
constexpr const char* kArchitectureKey = "comap_architecture";

std::string quoted(const std::filesystem::path& file) { return "model file '" + file.string() + "'"; }

std::string first_line(const std::string& s) { return s.substr(0, s.find('\n')); }

torch::serialize::InputArchive open_archive(const std::filesystem::path& file) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(file, ec))
    throw Exception(ErrorCode::kNotFound, quoted(file) + " does not exist; expected an actor model written by comap "
                                                          "(save_actor)");
  torch::serialize::InputArchive archive;
  try {
    archive.load_from(file.string());
  } catch (const c10::Error& e) {
    throw Exception(ErrorCode::kParseError, quoted(file) + " is not a readable model archive (truncated or another "
                                                           "kind of file?): " + first_line(e.what_without_backtrace()));
  }
  return archive;
}

ModelFileHeader header_of(torch::serialize::InputArchive& archive, const std::filesystem::path& file) {
  c10::IValue format, version, architecture;
  if (!archive.try_read(kFormatKey, format) || !format.isString() || format.toStringRef() != kModelFormat ||
      !archive.try_read(kVersionKey, version) || !version.isInt() || !archive.try_read(kArchitectureKey, architecture) ||
      !architecture.isString())
    throw Exception(ErrorCode::kParseError, quoted(file) + " has no comap model header; expected format '" +
                                                std::string(kModelFormat) + "' with a format version and an architecture");
  return {format.toStringRef(), version.toInt(), architecture.toStringRef()};
}

}  // namespace

void save_actor(const Actor& actor, const std::filesystem::path& file) {
  torch::serialize::OutputArchive archive;
  archive.write(kFormatKey, c10::IValue(std::string(kModelFormat)));
  archive.write(kVersionKey, c10::IValue(kModelFormatVersion));
  archive.write(kArchitectureKey, c10::IValue(actor->config().architecture()));
  actor->save(archive);
  auto tmp = file;
  tmp += ".tmp";
  try {
    archive.save_to(tmp.string());
  } catch (const c10::Error& e) {
    throw Exception(ErrorCode::kIoError, quoted(file) + " could not be written: " + first_line(e.what_without_backtrace()));
  }
  std::error_code ec;
  std::filesystem::rename(tmp, file, ec);
  if (ec) throw Exception(ErrorCode::kIoError, quoted(file) + " could not be written: " + ec.message());
}

ModelFileHeader read_model_header(const std::filesystem::path& file) {
  auto archive = open_archive(file);
  return header_of(archive, file);
}

void load_actor(Actor& actor, const std::filesystem::path& file) {
  auto archive = open_archive(file);
  const ModelFileHeader header = header_of(archive, file);
  if (header.format_version != kModelFormatVersion)
    throw Exception(ErrorCode::kInvalidArgument, quoted(file) + " has format version " +
                                                     std::to_string(header.format_version) + ", expected " +
                                                     std::to_string(kModelFormatVersion));
  const std::string expected = actor->config().architecture();
  if (header.architecture != expected)
    throw Exception(ErrorCode::kInvalidArgument,
                    quoted(file) + " holds architecture '" + header.architecture + "', expected '" + expected + "'");
  // Into a fresh actor first, so that a failure leaves `actor` as it was.
  Actor fresh(actor->config());
  try {
    fresh->load(archive);
  } catch (const c10::Error& e) {
    throw Exception(ErrorCode::kParseError, quoted(file) + ": its weights do not fit architecture '" + expected +
                                                "': " + first_line(e.what_without_backtrace()));
  }
  torch::NoGradGuard no_grad;
  const auto source = fresh->named_parameters();
  for (auto& p : actor->named_parameters()) p.value().copy_(source[p.key()]);
}

}  // namespace comap::neural
