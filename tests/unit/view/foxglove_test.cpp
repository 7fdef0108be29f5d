// The Foxglove WebSocket protocol's rules, one session at a time, without a
// socket: what a client is told on connection, what it may subscribe to and
// publish on, and the error status each kind of bad frame gets.
#include "comap/view/foxglove.hpp"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

namespace comap::view {
namespace {

using nlohmann::json;

std::vector<Channel> two_channels() {
  return {{1, "map", "foxglove.Grid", R"({"type": "object"})"}, {2, "robots", "comap.Robots", R"({"type": "object"})"}};
}

Session session(bool may_publish = true) { return Session(two_channels(), {"fleet/add"}, may_publish); }

std::string client_data(std::uint32_t channel, const std::string& payload) {
  std::string out(1, '\x01');
  for (int i = 0; i < 4; ++i) out.push_back(static_cast<char>((channel >> (8 * i)) & 0xFF));
  return out + payload;
}

/// The single error status of a reaction, its message.
std::string error_of(const Reaction& r) {
  if (r.replies.size() != 1) return std::to_string(r.replies.size()) + " replies";
  const json j = json::parse(r.replies[0]);
  EXPECT_EQ(j["op"], "status");
  EXPECT_EQ(j["level"], 2);
  return j["message"];
}

TEST(FoxgloveSession, TellsItsCapabilitiesAndAdvertisesEveryChannelWithItsSchema) {
  const json info = json::parse(session().server_info("comap view"));
  EXPECT_EQ(info["op"], "serverInfo");
  EXPECT_EQ(info["name"], "comap view");
  EXPECT_EQ(info["capabilities"], json::array({"clientPublish"}));
  EXPECT_EQ(info["supportedEncodings"], json::array({"json"}));
  EXPECT_EQ(json::parse(session(false).server_info("v"))["capabilities"], json::array());

  const json ad = json::parse(session().advertise());
  EXPECT_EQ(ad["op"], "advertise");
  ASSERT_EQ(ad["channels"].size(), 2u);
  EXPECT_EQ(ad["channels"][0]["id"], 1);
  EXPECT_EQ(ad["channels"][0]["topic"], "map");
  EXPECT_EQ(ad["channels"][0]["encoding"], "json");
  EXPECT_EQ(ad["channels"][0]["schemaName"], "foxglove.Grid");
  EXPECT_EQ(ad["channels"][0]["schemaEncoding"], "jsonschema");
}

TEST(FoxgloveSession, SubscriptionsFollowTheClientsIdsAndUnsubscribeEndsThem) {
  Session s = session();
  const Reaction r = s.on_text(R"({"op": "subscribe", "subscriptions": [{"id": 7, "channelId": 2}, {"id": 8, "channelId": 1}]})");
  EXPECT_TRUE(r.replies.empty());
  EXPECT_EQ(r.subscribed, (std::vector<std::uint32_t>{2, 1}));
  EXPECT_EQ(s.subscriptions_of(2), std::vector<std::uint32_t>{7});
  EXPECT_EQ(s.subscriptions_of(1), std::vector<std::uint32_t>{8});
  EXPECT_NE(error_of(s.on_text(R"({"op": "subscribe", "subscriptions": [{"id": 7, "channelId": 1}]})")).find("in use"),
            std::string::npos);
  EXPECT_TRUE(s.on_text(R"({"op": "unsubscribe", "subscriptionIds": [7]})").replies.empty());
  EXPECT_TRUE(s.subscriptions_of(2).empty());
  EXPECT_NE(error_of(s.on_text(R"({"op": "unsubscribe", "subscriptionIds": [7]})")).find("no subscription 7"),
            std::string::npos);
}

TEST(FoxgloveSession, EachKindOfBadFrameGetsAnErrorNamingIt) {
  Session s = session();
  EXPECT_NE(error_of(s.on_text("{nope")).find("malformed JSON"), std::string::npos);
  EXPECT_NE(error_of(s.on_text("[1, 2]")).find("\"op\""), std::string::npos);
  EXPECT_NE(error_of(s.on_text(R"({"op": 3})")).find("\"op\""), std::string::npos);
  EXPECT_NE(error_of(s.on_text(R"({"op": "getParameters"})")).find("unknown op \"getParameters\""), std::string::npos);
  EXPECT_NE(error_of(s.on_text(R"({"op": "subscribe"})")).find("\"subscriptions\" must be an array"), std::string::npos);
  EXPECT_NE(error_of(s.on_text(R"({"op": "subscribe", "subscriptions": [{"id": 1, "channelId": 99}]})")).find("no channel 99"),
            std::string::npos);
  EXPECT_NE(error_of(s.on_text(R"({"op": "subscribe", "subscriptions": [{"id": -1, "channelId": 1}]})")).find("unsigned"),
            std::string::npos);
  EXPECT_NE(error_of(s.on_text(std::string(SessionLimits{}.max_frame_bytes + 1, ' '))).find("bytes refused"),
            std::string::npos);
  EXPECT_NE(error_of(s.on_binary("")).find("empty"), std::string::npos);
  EXPECT_NE(error_of(s.on_binary("\x02\x01\x00\x00\x00")).find("opcode 2"), std::string::npos);
  EXPECT_NE(error_of(s.on_binary("\x01\x01")).find("4-byte channel id"), std::string::npos);
  EXPECT_NE(error_of(s.on_binary(client_data(5, "{}"))).find("channel 5, never advertised"), std::string::npos);
  // After all that, the session still serves.
  EXPECT_TRUE(s.on_text(R"({"op": "subscribe", "subscriptions": [{"id": 1, "channelId": 1}]})").replies.empty());
}

TEST(FoxgloveSession, AClientPublishesOnlyOnTheTopicsItMayAndOnlyWhenAllowed) {
  Session s = session();
  EXPECT_NE(error_of(s.on_text(R"({"op": "advertise", "channels": [{"id": 3, "topic": "fleet/teleport", "encoding": "json"}]})"))
                .find("not \"fleet/teleport\""),
            std::string::npos);
  EXPECT_NE(error_of(s.on_text(R"({"op": "advertise", "channels": [{"id": 3, "topic": "fleet/add", "encoding": "cdr"}]})"))
                .find("encoding must be json"),
            std::string::npos);
  EXPECT_TRUE(s.on_text(R"({"op": "advertise", "channels": [{"id": 3, "topic": "fleet/add", "encoding": "json"}]})").replies.empty());
  const Reaction r = s.on_binary(client_data(3, R"({"near": "robot_0"})"));
  EXPECT_TRUE(r.replies.empty());
  ASSERT_TRUE(r.message);
  EXPECT_EQ(r.message->topic, "fleet/add");
  EXPECT_EQ(r.message->payload, R"({"near": "robot_0"})");
  EXPECT_TRUE(s.on_text(R"({"op": "unadvertise", "channelIds": [3]})").replies.empty());
  EXPECT_NE(error_of(s.on_binary(client_data(3, "{}"))).find("never advertised"), std::string::npos);

  Session watcher = session(/*may_publish=*/false);
  EXPECT_NE(error_of(watcher.on_text(R"({"op": "advertise", "channels": [{"id": 3, "topic": "fleet/add"}]})")).find("token"),
            std::string::npos);
}

TEST(FoxgloveFrames, MessageDataIsTheOpcodeTheLittleEndianIdsAndThePayload) {
  const std::string f = message_data(0x01020304, 0x1122334455667788ULL, "{}");
  ASSERT_EQ(f.size(), 15u);
  const std::string expected("\x01\x04\x03\x02\x01\x88\x77\x66\x55\x44\x33\x22\x11{}", 15);
  EXPECT_EQ(f, expected);
}

}  // namespace
}  // namespace comap::view
