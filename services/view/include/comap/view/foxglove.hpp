#pragma once
// The Foxglove WebSocket protocol (subprotocol foxglove.websocket.v1), the
// part comap's live view speaks: the server's info and channels, a client's
// subscriptions, the channels a client advertises to publish on, and the
// binary message frames. One Session per connected client, free of sockets
// and of DDS, so that every rule (and every refusal) is tested without either.
//
// What a client sends that breaks the protocol (malformed JSON, an unknown
// op, a channel that does not exist, a frame over the size limit) gets a
// status message of level error naming what was wrong; the session and the
// server go on.

#include <cstdint>
#include <map>
#include <optional>
#include <set>
#include <string>
#include <string_view>
#include <vector>

#include <nlohmann/json_fwd.hpp>

namespace comap::view {

inline constexpr const char* kSubprotocol = "foxglove.websocket.v1";

/// A channel the server advertises: messages are JSON, described by a JSON Schema.
struct Channel {
  std::uint32_t id{0};
  std::string topic;
  std::string schema_name;
  std::string schema;  ///< JSON Schema text
};

/// A message a client published on one of the channels it advertised.
struct ClientMessage {
  std::string topic;
  std::string payload;  ///< JSON text, as advertised
};

/// What one frame from a client leads to: texts to send back (status
/// messages), and a message for the server to act on.
struct Reaction {
  std::vector<std::string> replies;
  std::optional<ClientMessage> message;
  std::vector<std::uint32_t> subscribed;  ///< channels this frame subscribed to
};

struct SessionLimits {
  std::size_t max_frame_bytes{64 * 1024};  ///< a client frame longer than this is refused
  std::size_t max_subscriptions{256};
  std::size_t max_client_channels{32};
};

enum class StatusLevel : int { kInfo = 0, kWarning = 1, kError = 2 };

/// {"op": "status", "level": L, "message": M}
std::string status_text(StatusLevel level, const std::string& message);

/// Nanoseconds since the Unix epoch: the protocol's timestamps.
std::uint64_t wall_clock_ns();

/// The binary Message Data frame: opcode 0x01, subscription id (uint32 LE),
/// receive time (uint64 LE nanoseconds), the payload.
std::string message_data(std::uint32_t subscription, std::uint64_t time_ns, std::string_view payload);

class Session {
 public:
  /// `client_topics`: the topics a client may publish on (its advertise of
  /// any other topic is refused); `may_publish`: whether this client may
  /// publish at all (a view bound beyond loopback needs a token for it).
  Session(std::vector<Channel> channels, std::set<std::string> client_topics, bool may_publish,
          SessionLimits limits = {});

  /// The two messages a client gets on connection, in order.
  std::string server_info(const std::string& name) const;
  std::string advertise() const;

  Reaction on_text(std::string_view frame);
  Reaction on_binary(std::string_view frame);

  /// This client's subscription ids on `channel` (usually none or one).
  std::vector<std::uint32_t> subscriptions_of(std::uint32_t channel) const;
  bool may_publish() const { return may_publish_; }

 private:
  Reaction refuse(const std::string& why) const;
  Reaction subscribe(const nlohmann::json& request);
  Reaction unsubscribe(const nlohmann::json& request);
  Reaction client_advertise(const nlohmann::json& request);
  Reaction client_unadvertise(const nlohmann::json& request);

  std::vector<Channel> channels_;
  std::set<std::string> client_topics_;
  bool may_publish_;
  SessionLimits limits_;
  std::map<std::uint32_t, std::uint32_t> subscriptions_;      // subscription id -> channel id
  std::map<std::uint32_t, std::string> client_channels_;      // client channel id -> topic
};

}  // namespace comap::view
