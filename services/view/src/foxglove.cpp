#include "comap/view/foxglove.hpp"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <chrono>
#include <cstring>

namespace comap::view {

using nlohmann::json;

namespace {

void put_le(std::string& out, std::uint64_t v, int bytes) {
  for (int i = 0; i < bytes; ++i) out.push_back(static_cast<char>((v >> (8 * i)) & 0xFF));
}

std::uint32_t get_u32_le(std::string_view s, std::size_t at) {
  std::uint32_t v = 0;
  for (int i = 3; i >= 0; --i) v = (v << 8) | static_cast<unsigned char>(s[at + static_cast<std::size_t>(i)]);
  return v;
}

/// A field that must be an unsigned 32-bit integer; nullopt otherwise.
std::optional<std::uint32_t> u32_field(const json& j, const char* name) {
  if (!j.is_object() || !j.contains(name)) return std::nullopt;
  const json& v = j.at(name);
  if (!v.is_number_unsigned() && !(v.is_number_integer() && v.get<std::int64_t>() >= 0)) return std::nullopt;
  const auto x = v.get<std::uint64_t>();
  if (x > 0xFFFFFFFFULL) return std::nullopt;
  return static_cast<std::uint32_t>(x);
}

/// The array field `name` of a request, or nullptr.
const json* array_field(const json& request, const char* name) {
  if (!request.contains(name) || !request.at(name).is_array()) return nullptr;
  return &request.at(name);
}

}  // namespace

std::uint64_t wall_clock_ns() {
  return static_cast<std::uint64_t>(
      std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::system_clock::now().time_since_epoch()).count());
}

std::string status_text(StatusLevel level, const std::string& message) {
  return json{{"op", "status"}, {"level", static_cast<int>(level)}, {"message", message}}.dump();
}

std::string message_data(std::uint32_t subscription, std::uint64_t time_ns, std::string_view payload) {
  std::string out;
  out.reserve(13 + payload.size());
  out.push_back(0x01);
  put_le(out, subscription, 4);
  put_le(out, time_ns, 8);
  out.append(payload);
  return out;
}

Session::Session(std::vector<Channel> channels, std::set<std::string> client_topics, bool may_publish,
                 SessionLimits limits)
    : channels_(std::move(channels)),
      client_topics_(std::move(client_topics)),
      may_publish_(may_publish),
      limits_(limits) {}

std::string Session::server_info(const std::string& name) const {
  json info{{"op", "serverInfo"}, {"name", name}, {"capabilities", json::array()}};
  if (may_publish_ && !client_topics_.empty()) {
    info["capabilities"].push_back("clientPublish");
    info["supportedEncodings"] = json::array({"json"});
  }
  return info.dump();
}

std::string Session::advertise() const {
  json list = json::array();
  for (const Channel& c : channels_)
    list.push_back({{"id", c.id},
                    {"topic", c.topic},
                    {"encoding", "json"},
                    {"schemaName", c.schema_name},
                    {"schema", c.schema},
                    {"schemaEncoding", "jsonschema"}});
  return json{{"op", "advertise"}, {"channels", list}}.dump();
}

Reaction Session::refuse(const std::string& why) const {
  Reaction r;
  r.replies.push_back(status_text(StatusLevel::kError, why));
  return r;
}

Reaction Session::on_text(std::string_view frame) {
  if (frame.size() > limits_.max_frame_bytes)
    return refuse("message of " + std::to_string(frame.size()) + " bytes refused: the limit is " +
                  std::to_string(limits_.max_frame_bytes));
  const json request = json::parse(frame.begin(), frame.end(), nullptr, /*allow_exceptions=*/false);
  if (request.is_discarded()) return refuse("malformed JSON: a text message must be a JSON object with an \"op\"");
  if (!request.is_object() || !request.contains("op") || !request.at("op").is_string())
    return refuse("a text message must be a JSON object with a string field \"op\"");
  const std::string op = request.at("op").get<std::string>();
  if (op == "subscribe") return subscribe(request);
  if (op == "unsubscribe") return unsubscribe(request);
  if (op == "advertise") return client_advertise(request);
  if (op == "unadvertise") return client_unadvertise(request);
  return refuse("unknown op \"" + op.substr(0, 64) + "\" (this server takes subscribe, unsubscribe, advertise, unadvertise)");
}

Reaction Session::subscribe(const json& request) {
  const json* list = array_field(request, "subscriptions");
  if (!list) return refuse("subscribe: \"subscriptions\" must be an array of {id, channelId}");
  Reaction r;
  for (const json& s : *list) {
    const auto id = u32_field(s, "id");
    const auto channel = u32_field(s, "channelId");
    if (!id || !channel) {
      r.replies.push_back(status_text(StatusLevel::kError, "subscribe: each subscription needs unsigned integers \"id\" and \"channelId\""));
      continue;
    }
    const bool known = std::any_of(channels_.begin(), channels_.end(), [&](const Channel& c) { return c.id == *channel; });
    if (!known) {
      r.replies.push_back(status_text(StatusLevel::kError, "subscribe: no channel " + std::to_string(*channel)));
      continue;
    }
    if (subscriptions_.count(*id)) {
      r.replies.push_back(status_text(StatusLevel::kError, "subscribe: subscription id " + std::to_string(*id) + " is in use"));
      continue;
    }
    if (subscriptions_.size() >= limits_.max_subscriptions) {
      r.replies.push_back(status_text(StatusLevel::kError, "subscribe: at most " + std::to_string(limits_.max_subscriptions) +
                                                               " subscriptions a client"));
      continue;
    }
    subscriptions_[*id] = *channel;
    r.subscribed.push_back(*channel);
  }
  return r;
}

Reaction Session::unsubscribe(const json& request) {
  const json* list = array_field(request, "subscriptionIds");
  if (!list) return refuse("unsubscribe: \"subscriptionIds\" must be an array of numbers");
  Reaction r;
  for (const json& v : *list) {
    const auto id = v.is_number_unsigned() ? std::optional<std::uint64_t>(v.get<std::uint64_t>()) : std::nullopt;
    if (!id || !subscriptions_.erase(static_cast<std::uint32_t>(*id)))
      r.replies.push_back(status_text(StatusLevel::kError, "unsubscribe: no subscription " + v.dump().substr(0, 32)));
  }
  return r;
}

Reaction Session::client_advertise(const json& request) {
  if (!may_publish_)
    return refuse("advertise: this client may not publish (a view bound beyond 127.0.0.1 needs ?token= in the URL)");
  const json* list = array_field(request, "channels");
  if (!list) return refuse("advertise: \"channels\" must be an array of {id, topic, encoding, schemaName}");
  Reaction r;
  for (const json& c : *list) {
    const auto id = u32_field(c, "id");
    const bool named = c.is_object() && c.contains("topic") && c.at("topic").is_string();
    if (!id || !named) {
      r.replies.push_back(status_text(StatusLevel::kError, "advertise: each channel needs an unsigned \"id\" and a string \"topic\""));
      continue;
    }
    const std::string topic = c.at("topic").get<std::string>();
    if (!client_topics_.count(topic)) {
      std::string known;
      for (const auto& t : client_topics_) known += (known.empty() ? "" : ", ") + t;
      r.replies.push_back(status_text(StatusLevel::kError, "advertise: clients may publish on " + known + ", not \"" +
                                                               topic.substr(0, 64) + "\""));
      continue;
    }
    if (c.contains("encoding") && c.at("encoding") != "json") {
      r.replies.push_back(status_text(StatusLevel::kError, "advertise: channel " + std::to_string(*id) + ": encoding must be json"));
      continue;
    }
    if (!client_channels_.count(*id) && client_channels_.size() >= limits_.max_client_channels) {
      r.replies.push_back(status_text(StatusLevel::kError, "advertise: at most " + std::to_string(limits_.max_client_channels) +
                                                               " channels a client"));
      continue;
    }
    client_channels_[*id] = topic;
  }
  return r;
}

Reaction Session::client_unadvertise(const json& request) {
  const json* list = array_field(request, "channelIds");
  if (!list) return refuse("unadvertise: \"channelIds\" must be an array of numbers");
  Reaction r;
  for (const json& v : *list)
    if (!v.is_number_unsigned() || !client_channels_.erase(static_cast<std::uint32_t>(v.get<std::uint64_t>())))
      r.replies.push_back(status_text(StatusLevel::kError, "unadvertise: no client channel " + v.dump().substr(0, 32)));
  return r;
}

Reaction Session::on_binary(std::string_view frame) {
  if (frame.size() > limits_.max_frame_bytes)
    return refuse("message of " + std::to_string(frame.size()) + " bytes refused: the limit is " +
                  std::to_string(limits_.max_frame_bytes));
  if (frame.empty()) return refuse("empty binary message");
  const auto opcode = static_cast<unsigned char>(frame[0]);
  if (opcode != 0x01)
    return refuse("binary opcode " + std::to_string(opcode) + " is not taken (only 1, Client Message Data)");
  if (frame.size() < 5) return refuse("Client Message Data needs a 4-byte channel id");
  const std::uint32_t channel = get_u32_le(frame, 1);
  const auto it = client_channels_.find(channel);
  if (it == client_channels_.end()) return refuse("Client Message Data on channel " + std::to_string(channel) + ", never advertised");
  Reaction r;
  r.message = ClientMessage{it->second, std::string(frame.substr(5))};
  return r;
}

std::vector<std::uint32_t> Session::subscriptions_of(std::uint32_t channel) const {
  std::vector<std::uint32_t> out;
  for (const auto& [id, c] : subscriptions_)
    if (c == channel) out.push_back(id);
  return out;
}

}  // namespace comap::view
