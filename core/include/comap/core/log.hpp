#pragma once
// Logging through spdlog: one stderr logger per program, named after it.

#include <spdlog/spdlog.h>

#include <string>

namespace comap {

/// Sets up the default logger (stderr, "[time] [name] [level] message") and
/// its level: trace, debug, info, warn, error or off. Throws comap::Exception
/// for an unknown level. Safe to call more than once.
void init_logging(const std::string& program_name, const std::string& level = "info");

}  // namespace comap
