// The live view's messages: the map as a foxglove.Grid whose cells decode to
// the map's states, base64 against RFC 4648's vectors, and the thinning that
// keeps paths and the coverage curve small.
#include "comap/view/channels.hpp"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "comap/core/result.hpp"

namespace comap::view {
namespace {

using nlohmann::json;

std::string decode64(const std::string& text) {
  static const std::string alphabet = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  int bits = 0, value = 0;
  for (char c : text) {
    if (c == '=') break;
    value = (value << 6) | static_cast<int>(alphabet.find(c));
    bits += 6;
    if (bits >= 8) {
      bits -= 8;
      out.push_back(static_cast<char>((value >> bits) & 0xFF));
    }
  }
  return out;
}

TEST(ViewChannels, Base64MatchesTheRfcVectors) {
  EXPECT_EQ(base64(""), "");
  EXPECT_EQ(base64("f"), "Zg==");
  EXPECT_EQ(base64("fo"), "Zm8=");
  EXPECT_EQ(base64("foo"), "Zm9v");
  EXPECT_EQ(base64("foob"), "Zm9vYg==");
  EXPECT_EQ(base64("fooba"), "Zm9vYmE=");
  EXPECT_EQ(base64("foobar"), "Zm9vYmFy");
}

TEST(ViewChannels, TheMapIsAFoxgloveGridOfTheCellsStates) {
  GridGeometry g;
  g.width = 3;
  g.height = 2;
  g.resolution = 0.1;
  g.origin = {-1.0, 2.0};
  OccupancyMap map(g);
  map.set({1, 0}, CellState::kFree);
  map.set({2, 1}, CellState::kOccupied);
  const json grid = json::parse(map_message(map, {1'500'000'000'250ULL, 7, 12}));
  EXPECT_EQ(grid["map_id"], 7);
  EXPECT_EQ(grid["map_version"], 12);
  EXPECT_EQ(grid["column_count"], 3);
  EXPECT_EQ(grid["row_stride"], 3);
  EXPECT_EQ(grid["cell_stride"], 1);
  EXPECT_DOUBLE_EQ(grid["cell_size"]["x"].get<double>(), 0.1);
  EXPECT_DOUBLE_EQ(grid["pose"]["position"]["x"].get<double>(), -1.0);
  EXPECT_DOUBLE_EQ(grid["pose"]["position"]["y"].get<double>(), 2.0);
  EXPECT_EQ(grid["timestamp"]["sec"], 1500);
  EXPECT_EQ(grid["timestamp"]["nsec"], 250);
  EXPECT_EQ(grid["fields"][0]["name"], "state");
  EXPECT_EQ(decode64(grid["data"]), std::string("\x00\x01\x00\x00\x00\x02", 6)) << "row 0 first, along +x";
}

TEST(ViewChannels, EveryChannelHasAnObjectSchemaAndADistinctIdAndTopic) {
  std::set<std::uint32_t> ids;
  std::set<std::string> topics;
  for (const Channel& c : view_channels()) {
    EXPECT_EQ(json::parse(c.schema)["type"], "object") << c.topic;
    EXPECT_TRUE(ids.insert(c.id).second) << c.topic;
    EXPECT_TRUE(topics.insert(c.topic).second) << c.topic;
  }
  EXPECT_EQ(topics.size(), 9u);
}

TEST(ViewChannels, TilesCarryEveryTileChangedSinceTheWholeMapAndRebuildIt) {
  GridGeometry g;
  g.width = 40;  // a 32-cell tile and an 8-cell one across
  g.height = 33;
  OccupancyMap base(g);
  base.set({3, 3}, CellState::kFree);
  OccupancyMap now = base;
  now.set({35, 2}, CellState::kOccupied);  // tile (1, 0), 8 x 32 cells
  now.set({0, 32}, CellState::kFree);      // tile (0, 1), 32 x 1
  const json m = json::parse(map_tiles_message(base, now, {2'000'000'005ULL, 4, 9}));
  EXPECT_EQ(m["map_id"], 4);
  EXPECT_EQ(m["map_version"], 9);
  EXPECT_EQ(m["timestamp"]["sec"], 2);
  EXPECT_EQ(m["timestamp"]["nsec"], 5);
  ASSERT_EQ(m["tiles"].size(), 2u) << m.dump();
  // Applied onto the whole map's cells, they give the map now.
  std::string cells = decode64(json::parse(map_message(base, {0, 4, 1}))["data"]);
  for (const json& t : m["tiles"]) {
    const std::string data = decode64(t["data"]);
    const int w = t["width"], h = t["height"], col = t["col"], row = t["row"];
    ASSERT_EQ(data.size(), static_cast<std::size_t>(w * h));
    for (int y = 0; y < h; ++y) cells.replace(static_cast<std::size_t>((row + y) * g.width + col), w, data, y * w, w);
  }
  EXPECT_EQ(cells, decode64(json::parse(map_message(now, {0, 5, 9}))["data"]));
  EXPECT_EQ(json::parse(map_tiles_message(now, now, {0, 5, 9}))["tiles"].size(), 0u);
  OccupancyMap other(GridGeometry{10, 10, 0.1, {}});
  EXPECT_THROW(map_tiles_message(other, now, {0, 5, 9}), Exception);
}

TEST(ViewChannels, TheRecentBoxIsAGridOfEveryChangedCellPlacedByItsPose) {
  GridGeometry g;
  g.width = 40;
  g.height = 30;
  g.resolution = 0.05;
  g.origin = {-1.0, 2.0};
  OccupancyMap base(g);
  base.set({3, 3}, CellState::kFree);
  OccupancyMap now = base;
  now.set({5, 7}, CellState::kFree);
  now.set({12, 4}, CellState::kOccupied);
  now.set({3, 3}, CellState::kOccupied);
  const json box = json::parse(map_recent_message(base, now, {0, 4, 9}));
  EXPECT_EQ(box["column_count"], 10);  // columns 3..12
  EXPECT_EQ(box["row_stride"], 10);
  EXPECT_DOUBLE_EQ(box["pose"]["position"]["x"].get<double>(), -1.0 + 3 * 0.05);
  EXPECT_DOUBLE_EQ(box["pose"]["position"]["y"].get<double>(), 2.0 + 3 * 0.05);
  EXPECT_GT(box["pose"]["position"]["z"].get<double>(), 0.0) << "drawn over the whole map";
  EXPECT_EQ(box["map_version"], 9);
  // Its cells are the map now over rows 3..7 and columns 3..12.
  const std::string cells = decode64(box["data"]);
  ASSERT_EQ(cells.size(), 50u);
  const std::string whole = decode64(json::parse(map_message(now, {0, 5, 9}))["data"]);
  for (int y = 0; y < 5; ++y) EXPECT_EQ(cells.substr(y * 10, 10), whole.substr((3 + y) * 40 + 3, 10)) << "row " << 3 + y;
  // Nothing changed: one cell, as the map has it.
  const json none = json::parse(map_recent_message(now, now, {0, 5, 9}));
  EXPECT_EQ(none["column_count"], 1);
  EXPECT_EQ(decode64(none["data"]), whole.substr(0, 1));
  EXPECT_THROW(map_recent_message(OccupancyMap(GridGeometry{10, 10, 0.1, {}}), now, {0, 5, 9}), Exception);
}

TEST(ViewChannels, PathsAndTheCoverageCurveAreThinned) {
  std::vector<Point2> path;
  for (int i = 0; i <= 100; ++i) thin_append(path, {0.01 * i, 0.0}, 0.095);
  EXPECT_EQ(path.size(), 11u);  // one every 10 cm of the metre
  std::vector<std::pair<int, double>> curve;
  for (int s = 0; s < 5000; ++s) curve.emplace_back(s, s / 50.0);
  const auto thin = thin_curve(curve, 500);
  ASSERT_EQ(thin.size(), 500u);
  EXPECT_EQ(thin.front().first, 0);
  EXPECT_EQ(thin.back().first, 4999);
  EXPECT_EQ(thin_curve({{0, 1.0}, {1, 2.0}}, 500).size(), 2u);
}

}  // namespace
}  // namespace comap::view
