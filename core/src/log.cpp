#include "comap/core/log.hpp"

#include <spdlog/sinks/stdout_color_sinks.h>

#include <memory>

#include "comap/core/result.hpp"

namespace comap {

void init_logging(const std::string& program_name, const std::string& level) {
  const auto lvl = spdlog::level::from_str(level);
  // from_str maps anything unknown to "off", which would silence a typo.
  if (lvl == spdlog::level::off && level != "off")
    throw Exception(ErrorCode::kInvalidArgument,
                    "log level '" + level + "': expected one of trace, debug, info, warn, error, off");
  // Built outside spdlog's registry, so a second call replaces the logger instead of throwing.
  auto logger = std::make_shared<spdlog::logger>(program_name, std::make_shared<spdlog::sinks::stderr_color_sink_mt>());
  logger->set_pattern("[%H:%M:%S.%e] [" + program_name + "] [%^%l%$] %v");
  logger->set_level(lvl);
  spdlog::set_default_logger(logger);
}

}  // namespace comap
