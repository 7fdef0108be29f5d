// `comap view` on a running fleet, spoken to as Foxglove Studio would: the
// real programs from build/bin (`comap up` in real time, `comap view`), a
// WebSocket client in foxglove.websocket.v1. It checks the page, the server's
// info and advertised schemas, one message of every channel against what the
// fleet is, a robot added and removed through the socket, and that bad input
// (unknown ops, malformed or oversized messages, channels that do not exist,
// a flood) gets a protocol error while the view and the fleet keep running.
#include <gtest/gtest.h>
#include <sys/socket.h>
#include <unistd.h>

#include <utility>  // before asio: boost 1.74 uses std::exchange without it

#include <boost/asio.hpp>
#include <boost/beast.hpp>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <map>
#include <optional>
#include <regex>
#include <sstream>
#include <cstdio>
#include <thread>

#include "comap/dds/domain_lease.hpp"
#include "../file_contents.hpp"
#include "../foxglove_client.hpp"
#include "services.hpp"

namespace comap {
namespace {

namespace fs = std::filesystem;
using testing::client_message;
using testing::FoxgloveClient;
namespace asio = boost::asio;
namespace beast = boost::beast;
namespace http = beast::http;
namespace websocket = beast::websocket;
using tcp = asio::ip::tcp;
using nlohmann::json;
using namespace std::chrono_literals;
using Clock = std::chrono::steady_clock;

/// GET `target`: the status and the body.
std::pair<int, std::string> http_get(std::uint16_t port, const std::string& target, bool upgrade_without_subprotocol = false) {
  asio::io_context io;
  beast::tcp_stream stream(io);
  tcp::resolver resolver(io);
  stream.connect(resolver.resolve("127.0.0.1", std::to_string(port)));
  http::request<http::empty_body> req(http::verb::get, target, 11);
  req.set(http::field::host, "127.0.0.1");
  if (upgrade_without_subprotocol) {
    req.set(http::field::connection, "Upgrade");
    req.set(http::field::upgrade, "websocket");
    req.set(http::field::sec_websocket_version, "13");
    req.set(http::field::sec_websocket_key, "dGhlIHNhbXBsZSBub25jZQ==");
  }
  http::write(stream, req);
  beast::flat_buffer buffer;
  http::response<http::string_body> res;
  http::read(stream, buffer, res);
  return {static_cast<int>(res.result_int()), res.body()};
}

class View : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("comap-view-test-" + std::to_string(getpid()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
    lease_ = dds::DomainLease::acquire(1, 200);
    ASSERT_TRUE(lease_) << "every DDS domain in 1..200 is held by another test";
    const std::string domain = std::to_string(lease_->domain());
    const std::string comap = std::string(COMAP_BIN_DIR) + "/comap";
    // Real time, slow enough that the episode outlasts the test.
    fleet_.emplace("comap up", comap,
                   std::vector<std::string>{"up", "--domain", domain, "--out", (dir_ / "up").string(), "--scene",
                                            "gibson-large:1", "--planner", "greedy", "--rate-hz", "10", "--seed", "2",
                                            "--no-restart"},
                   (dir_ / "up.log").string());
    view_.emplace("comap view", comap, std::vector<std::string>{"view", "--domain", domain, "--port", "0"},
                  (dir_ / "view.log").string());
    port_ = testing::view_port_from_log((dir_ / "view.log").string(), [&] { return view_->running(); });
    ASSERT_NE(port_, 0) << "comap view printed no address:\n" << testing::read_text(dir_ / "view.log");
  }
  void TearDown() override {
    if (view_) view_->stop();
    if (fleet_) fleet_->stop();
    fs::remove_all(dir_);
  }

  /// Connects, checks the handshake, subscribes to every advertised channel
  /// (subscription id = channel id) and returns the channels by topic.
  std::map<std::string, json> connect_and_subscribe(FoxgloveClient& client) {
    std::map<std::string, json> channels;
    EXPECT_EQ(client.subprotocol(), "foxglove.websocket.v1");
    const auto info = client.read_text();
    EXPECT_TRUE(info && (*info)["op"] == "serverInfo") << (info ? info->dump() : "nothing");
    if (info) {
      const json& caps = (*info)["capabilities"];
      EXPECT_NE(std::find(caps.begin(), caps.end(), "clientPublish"), caps.end()) << info->dump();
    }
    const auto ad = client.read_text();
    EXPECT_TRUE(ad && (*ad)["op"] == "advertise") << (ad ? ad->dump() : "nothing");
    if (!ad) return channels;
    json subscriptions = json::array();
    for (const json& c : (*ad)["channels"]) {
      channels[c["topic"]] = c;
      subscriptions.push_back({{"id", c["id"]}, {"channelId", c["id"]}});
    }
    client.send_text(json{{"op", "subscribe"}, {"subscriptions", subscriptions}}.dump());
    return channels;
  }

  fs::path dir_;
  std::optional<dds::DomainLease> lease_;
  std::optional<cli::ChildProcess> fleet_, view_;
  std::uint16_t port_{0};
};

TEST_F(View, ServesThePageAndEveryChannelAsFoxgloveStudioReadsThem) {
  const auto [status, page] = http_get(port_, "/");
  EXPECT_EQ(status, 200);
  EXPECT_NE(page.find("foxglove.websocket.v1"), std::string::npos) << "the page is a client of the protocol";
  EXPECT_EQ(http_get(port_, "/no-such-page").first, 404);
  EXPECT_EQ(http_get(port_, "/", /*upgrade_without_subprotocol=*/true).first, 400);

  FoxgloveClient client(port_);
  auto channels = connect_and_subscribe(client);
  for (const char* topic :
       {"map", "map/tiles", "map/recent", "robots", "trajectories", "frontiers", "episode", "services", "fleet/reply"}) {
    ASSERT_TRUE(channels.count(topic)) << "no channel " << topic;
    EXPECT_EQ(channels[topic]["encoding"], "json");
    EXPECT_EQ(channels[topic]["schemaEncoding"], "jsonschema");
    const json schema = json::parse(channels[topic]["schema"].get<std::string>());
    EXPECT_EQ(schema["type"], "object") << topic;
  }
  EXPECT_EQ(channels["map"]["schemaName"], "foxglove.Grid");
  EXPECT_EQ(channels["map/recent"]["schemaName"], "foxglove.Grid");
  auto id = [&](const char* topic) { return channels[topic]["id"].get<std::uint32_t>(); };

  std::map<std::uint32_t, json> latest;
  std::vector<json> statuses;
  auto robots = [&]() -> std::size_t { return latest.count(id("robots")) ? latest[id("robots")]["robots"].size() : 0; };
  auto service_kinds = [&] {
    std::set<std::string> kinds;
    if (latest.count(id("services")))
      for (const json& s : latest[id("services")]["services"]) kinds.insert(s["kind"].get<std::string>());
    return kinds;
  };
  // One message of every channel but the replies, with the fleet's three robots and a map with free cells.
  ASSERT_TRUE(client.collect(latest, statuses, [&] {
    for (const char* t : {"map", "map/tiles", "map/recent", "robots", "trajectories", "frontiers", "episode", "services"})
      if (!latest.count(id(t))) return false;
    return robots() == 3 && latest[id("episode")]["step"].get<int>() > 0 && service_kinds().size() == 3 &&
           latest[id("map/tiles")]["map_id"] == latest[id("map")]["map_id"] && !latest[id("map/tiles")]["tiles"].empty() &&
           latest[id("map/recent")]["map_version"] >= latest[id("map")]["map_version"];
  })) << "channels seen: " << latest.size() << "\n" << testing::read_text(dir_ / "view.log");
  const json& grid = latest[id("map")];
  const int columns = grid["column_count"];
  EXPECT_GT(columns, 0);
  EXPECT_EQ(grid["fields"][0]["name"], "state");
  const std::string data = grid["data"];
  EXPECT_EQ(data.size() % 4, 0u);
  EXPECT_EQ((data.size() / 4 * 3 - (data.size() && data.back() == '=') - (data.size() > 1 && data[data.size() - 2] == '=')) %
                static_cast<std::size_t>(columns),
            0u)
      << "the grid's cells fill whole rows";
  // The box for Foxglove Studio: a part of the same grid, of a map version no older than the whole map's.
  const json& recent = latest[id("map/recent")];
  EXPECT_GE(recent["map_version"].get<int>(), grid["map_version"].get<int>());
  EXPECT_LE(recent["column_count"].get<int>(), columns);
  EXPECT_EQ(recent["cell_size"], grid["cell_size"]);
  EXPECT_GT(recent["pose"]["position"]["z"].get<double>(), 0.0);
  for (const json& r : latest[id("robots")]["robots"]) {
    EXPECT_TRUE(r["x"].is_number() && r["y"].is_number() && r["theta"].is_number()) << r.dump();
    EXPECT_EQ(r["source"], "sim");
  }
  EXPECT_EQ(latest[id("episode")]["scene"], "gibson-large:1");
  EXPECT_FALSE(latest[id("episode")]["coverage"].empty());
  EXPECT_EQ(service_kinds(), (std::set<std::string>{"sim", "mapping", "planner"})) << latest[id("services")].dump();

  // A robot added, then removed, through the socket.
  client.send_text(json{{"op", "advertise"},
                        {"channels", {{{"id", 1}, {"topic", "fleet/add"}, {"encoding", "json"}, {"schemaName", "a"}},
                                      {{"id", 2}, {"topic", "fleet/remove"}, {"encoding", "json"}, {"schemaName", "r"}}}}}
                       .dump());
  client.send_binary(client_message(1, json{{"id", "visitor"}}));
  ASSERT_TRUE(client.collect(latest, statuses, [&] {
    if (!latest.count(id("fleet/reply")) || !latest.count(id("robots"))) return false;
    for (const json& r : latest[id("robots")]["robots"])
      if (r["id"] == "visitor") return true;
    return false;
  })) << "the added robot never showed; statuses: " << json(statuses).dump();
  EXPECT_EQ(latest[id("fleet/reply")]["ok"], true) << latest[id("fleet/reply")].dump();
  EXPECT_EQ(latest[id("fleet/reply")]["robot_id"], "visitor");
  latest.erase(id("fleet/reply"));
  client.send_binary(client_message(2, json{{"id", "visitor"}}));
  ASSERT_TRUE(client.collect(latest, statuses, [&] {
    return latest.count(id("fleet/reply")) && latest[id("fleet/reply")]["action"] == "remove" && robots() == 3;
  })) << json(statuses).dump();
  EXPECT_EQ(latest[id("fleet/reply")]["ok"], true) << latest[id("fleet/reply")].dump();
  EXPECT_TRUE(statuses.empty()) << json(statuses).dump();
}

TEST_F(View, BadInputGetsAProtocolErrorAndTheViewAndTheFleetGoOn) {
  FoxgloveClient client(port_);
  auto channels = connect_and_subscribe(client);
  const std::uint32_t episode = channels["episode"]["id"];
  std::map<std::uint32_t, json> latest;
  std::vector<json> statuses;
  auto error_naming = [&](const std::string& words) {
    return client.collect(latest, statuses, [&] {
      for (const json& s : statuses)
        if (s["op"] == "status" && s["level"] == 2 && s["message"].get<std::string>().find(words) != std::string::npos)
          return true;
      return false;
    }, 10s);
  };
  client.send_text("{\"op\": \"dance\"}");
  EXPECT_TRUE(error_naming("unknown op \"dance\"")) << json(statuses).dump();
  client.send_text("{not json");
  EXPECT_TRUE(error_naming("malformed JSON")) << json(statuses).dump();
  client.send_text(json{{"op", "subscribe"}, {"subscriptions", {{{"id", 99}, {"channelId", 999}}}}}.dump());
  EXPECT_TRUE(error_naming("no channel 999")) << json(statuses).dump();
  client.send_text(std::string(100 * 1024, ' '));
  EXPECT_TRUE(error_naming("bytes refused")) << json(statuses).dump();
  client.send_binary(client_message(7, json::object()));
  EXPECT_TRUE(error_naming("never advertised")) << json(statuses).dump();
  client.send_text(json{{"op", "advertise"}, {"channels", {{{"id", 1}, {"topic", "fleet/teleport"}, {"encoding", "json"}}}}}.dump());
  EXPECT_TRUE(error_naming("not \"fleet/teleport\"")) << json(statuses).dump();
  client.send_text(json{{"op", "advertise"}, {"channels", {{{"id", 1}, {"topic", "fleet/add"}, {"encoding", "json"}}}}}.dump());
  client.send_binary(client_message(1, json{{"near", "no robot/at all"}}));
  EXPECT_TRUE(error_naming("fleet/add")) << json(statuses).dump();

  // A flood: the replies are bounded (some dropped, with a warning), the session goes on.
  for (int i = 0; i < 2000; ++i) client.send_text("{\"op\": \"flood\"}");
  statuses.clear();
  latest.clear();
  const bool still_served = client.collect(latest, statuses, [&] { return latest.count(episode) > 0; }, 30s);
  EXPECT_TRUE(still_served) << "no episode message after the flood";

  // Over the hard limit the server closes this connection (1009); others are served.
  client.send_text(std::string(2 << 20, 'x'));
  const auto after = Clock::now() + 10s;
  while (!client.closed() && Clock::now() < after) client.read();
  // The close frame (1009, message too big) may be lost to the reset of a
  // connection closed while the client still writes: either way it ends.
  EXPECT_TRUE(client.closed()) << client.last_error();
  if (client.close_code() != 0) {
    EXPECT_EQ(client.close_code(), 1009);
  }
  ASSERT_TRUE(view_->running()) << testing::read_text(dir_ / "view.log");
  FoxgloveClient second(port_);
  connect_and_subscribe(second);
  std::map<std::uint32_t, json> again;
  std::vector<json> none;
  int first_step = -1;
  EXPECT_TRUE(second.collect(again, none, [&] {
    if (!again.count(episode)) return false;
    const int step = again[episode]["step"];
    if (first_step < 0) first_step = step;
    again.erase(episode);
    return step > first_step;  // the fleet still steps
  })) << "the fleet stopped stepping: " << second.last_error() << " closed " << second.closed();
  EXPECT_TRUE(view_->running());
  EXPECT_TRUE(fleet_->running());
}

/// Runs `command` through the shell; its standard output.
std::string output_of(const std::string& command) {
  std::string out;
  if (FILE* pipe = ::popen(command.c_str(), "r")) {
    char buf[4096];
    while (std::size_t n = std::fread(buf, 1, sizeof buf, pipe)) out.append(buf, n);
    ::pclose(pipe);
  }
  return out;
}

TEST_F(View, ThePageInAHeadlessBrowserShowsEveryRobotThatComapStatusLists) {
  const std::string chromium = COMAP_CHROMIUM;
  if (chromium.empty()) GTEST_SKIP() << "no chromium found when the build was configured (./dev installs it)";
  const std::string domain = std::to_string(lease_->domain());
  // The robots comap status lists, once the three are there.
  std::vector<std::string> listed;
  const auto deadline = Clock::now() + 60s;
  while (listed.size() < 3 && Clock::now() < deadline) {
    const std::string status = output_of(std::string(COMAP_BIN_DIR) + "/comap status --domain " + domain + " 2>&1");
    std::smatch m;
    listed.clear();
    if (std::regex_search(status, m, std::regex(R"(robots alive: \d+((?: \S+)*))"))) {
      std::istringstream words(m[1].str());
      for (std::string w; words >> w;) listed.push_back(w);
    }
  }
  ASSERT_EQ(listed.size(), 3u) << "comap status never listed the three robots";

  // The page as Chromium renders it after its script ran for a while
  // (virtual time). Virtual time runs on while the page only waits for its
  // WebSocket, so on a loaded machine the DOM can be taken before the first
  // messages came: up to five tries, each a fresh page.
  const std::string browser = "'" + chromium + "' --headless=new --no-sandbox --disable-gpu --window-size=1280,800 " +
                              "--virtual-time-budget=8000 ";
  const std::string url = "http://127.0.0.1:" + std::to_string(port_) + "/";
  auto lists_every_robot = [&](const std::string& dom) {
    return std::all_of(listed.begin(), listed.end(), [&](const std::string& id) { return dom.find("<td>" + id + "</td>") != std::string::npos; });
  };
  std::string dom;
  for (int attempt = 0; attempt < 5 && (dom.empty() || !lists_every_robot(dom)); ++attempt) {
    if (attempt) std::this_thread::sleep_for(2s);
    dom = output_of(browser + "--dump-dom " + url + " 2>/dev/null");
  }
  EXPECT_NE(dom.find("connected to 127.0.0.1:" + std::to_string(port_)), std::string::npos) << dom.substr(0, 2000);
  EXPECT_NE(dom.find("on gibson-large:1"), std::string::npos) << "no episode line";
  for (const std::string& id : listed) EXPECT_NE(dom.find("<td>" + id + "</td>"), std::string::npos) << id << " not on the page";

  // A screenshot, kept as the test's artefact.
  const fs::path artefacts = fs::path(COMAP_TEST_ARTEFACTS);
  fs::create_directories(artefacts);
  output_of(browser + "--screenshot=" + (artefacts / "view_page.png").string() + " " + url + " >/dev/null 2>&1");
  EXPECT_GT(fs::exists(artefacts / "view_page.png") ? fs::file_size(artefacts / "view_page.png") : 0u, 10000u);
}

}  // namespace
}  // namespace comap
