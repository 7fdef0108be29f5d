#include "comap/neural/archive.hpp"

#include <system_error>

#include "comap/core/result.hpp"

namespace comap::neural {

std::string first_line(const std::string& message) { return message.substr(0, message.find('\n')); }

void save_archive(torch::serialize::OutputArchive& archive, const std::filesystem::path& file, const std::string& what) {
  auto tmp = file;
  tmp += ".tmp";
  try {
    archive.save_to(tmp.string());
  } catch (const c10::Error& e) {
    throw Exception(ErrorCode::kIoError, what + " could not be written: " + first_line(e.what_without_backtrace()));
  }
  std::error_code ec;
  std::filesystem::rename(tmp, file, ec);
  if (ec) throw Exception(ErrorCode::kIoError, what + " could not be written: " + ec.message());
}

torch::serialize::InputArchive load_archive(const std::filesystem::path& file, const std::string& what,
                                            const std::string& expected, const std::string& kind) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(file, ec))
    throw Exception(ErrorCode::kNotFound, what + " does not exist; expected " + expected);
  torch::serialize::InputArchive archive;
  try {
    archive.load_from(file.string());
  } catch (const c10::Error& e) {
    throw Exception(ErrorCode::kParseError, what + " is not a readable " + kind + " (truncated or another kind of file?): " +
                                                first_line(e.what_without_backtrace()));
  }
  return archive;
}

torch::serialize::InputArchive load_archive(const std::vector<std::uint8_t>& bytes, const std::string& what,
                                            const std::string& kind) {
  torch::serialize::InputArchive archive;
  try {
    archive.load_from(reinterpret_cast<const char*>(bytes.data()), bytes.size());
  } catch (const c10::Error& e) {
    throw Exception(ErrorCode::kParseError, what + " is not a readable " + kind + " (truncated or another kind of data?): " +
                                                first_line(e.what_without_backtrace()));
  }
  return archive;
}

}  // namespace comap::neural
