#pragma once
// The live view's web server (Boost.Beast on one thread of its own): GET /
// serves the page, a WebSocket upgrade that offers foxglove.websocket.v1
// becomes a Foxglove session (foxglove.hpp). Foxglove Studio connects to it as
// it is; the bundled page is another client of the same protocol.
//
// Slow clients never make it queue without bound: each client holds at most
// the latest message of each channel it has not been sent yet (a newer one
// replaces it: intermediate frames are dropped) and a bounded list of replies.

#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include "comap/view/foxglove.hpp"

namespace comap::view {

struct ServerOptions {
  std::string bind{"127.0.0.1"};
  std::uint16_t port{8765};  ///< 0: any free port (port() tells which)
  std::string name{"comap view"};
  std::string page;          ///< the HTML served at / and /index.html
  /// When not empty, a client may publish (change the fleet) only with
  /// ?token=TOKEN in its WebSocket URL; everyone may watch.
  std::string token;
  std::size_t max_clients{32};
  std::size_t max_replies{64};  ///< replies queued for one client; more are dropped, with a warning
  SessionLimits limits;
};

/// What the server does with a client's message: nothing to say back
/// (nullopt), or why it is refused (sent to that client as an error status).
using ClientMessageHandler = std::function<std::optional<std::string>(const ClientMessage&)>;

class Server final {
 public:
  /// Listens at once; throws comap::Exception naming the address when it cannot.
  Server(ServerOptions options, std::vector<Channel> channels, std::set<std::string> client_topics,
         ClientMessageHandler on_message);
  ~Server();
  Server(const Server&) = delete;
  Server& operator=(const Server&) = delete;

  std::uint16_t port() const;
  /// Sends `payload` on `channel` to every client subscribed to it; a
  /// message of that channel still waiting for a slow client is replaced.
  /// Any thread.
  void publish(std::uint32_t channel, std::string payload);
  /// Clients connected now.
  std::size_t clients() const;

  struct Impl;  // the io thread, the acceptor and the sessions (server.cpp)

 private:
  std::unique_ptr<Impl> impl_;
};

}  // namespace comap::view
