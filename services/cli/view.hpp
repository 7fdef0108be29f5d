#pragma once
// comap view: a participant on the fleet's domain that serves the live view
// (comap::view): a web page, and a WebSocket in the Foxglove protocol that
// Foxglove Studio reads as it is. It follows what the services publish (the
// map, the robots, their goals, the episode, the services' health) and
// passes a client's robot requests to the simulator as `comap robot` does.

#include <cstdint>
#include <string>

namespace comap::cli {

struct ViewOptions {
  std::uint32_t domain{0};
  std::string profile;
  std::string bind{"127.0.0.1"};
  std::uint16_t port{8765};
  /// Needed to change the fleet when bound beyond loopback; one is made up
  /// (and printed) when none is given there.
  std::string token;
  double rate_hz{5};  ///< robots and episode; the map, paths and services at most once a second
};

/// Serves until Ctrl-C (or SIGTERM). Returns the exit status.
int run_view(const ViewOptions& options);

}  // namespace comap::cli
