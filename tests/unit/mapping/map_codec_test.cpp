#include "comap/core/map_codec.hpp"

#include <gtest/gtest.h>

#include "comap/core/rng.hpp"
#include "comap/mapping/mapper.hpp"
#include "comap/sim/scene_generator.hpp"
#include "mapping_test_util.hpp"

namespace comap::mapping {
namespace {

TEST(MapCodec, TilesAndSnapshotsRoundTripOverAWholeEpisode) {
  const Scene scene = sim::generate_scene("gibson-large", 1);
  const GridGeometry geometry = scene.map_geometry(480);
  Mapper mapper(geometry);
  testing::RandomWalk walk(scene, mapper, 5);
  OccupancyMap replica(geometry);
  ASSERT_TRUE(apply_patch(replica, encode_patch(mapper.map(), mapper.take_changed_tiles(), mapper.tile_size())).ok());
  std::size_t bytes = 0;
  for (int t = 0; t < 300; ++t) {
    ASSERT_EQ(mapper.integrate_all(walk.step()), 3u);
    const MapPatch patch = encode_patch(mapper.map(), mapper.take_changed_tiles(), mapper.tile_size());
    bytes += patch.byte_size();
    ASSERT_TRUE(apply_patch(replica, patch).ok());
    ASSERT_EQ(replica, mapper.map()) << "step " << t;
  }
  EXPECT_GT(bytes, 0u);
  const auto decoded = decode_snapshot(encode_snapshot(mapper.map()));
  ASSERT_TRUE(decoded.ok());
  EXPECT_EQ(*decoded, mapper.map());
}

TEST(MapCodec, LongRunsAndEdgeTilesRoundTrip) {
  OccupancyMap m(GridGeometry{100, 70, 0.1, {0, 0}});  // 100 x 70: edge tiles are clipped
  Rng rng(1);
  for (int y = 0; y < 70; ++y)
    for (int x = 0; x < 100; ++x)
      if (x > 40) m.set({x, y}, static_cast<CellState>(rng.uniform_int(0, 2)));
  std::vector<Cell> all;
  for (int ty = 0; ty < 3; ++ty)
    for (int tx = 0; tx < 4; ++tx) all.push_back({tx, ty});
  OccupancyMap copy(m.geometry());
  ASSERT_TRUE(apply_patch(copy, encode_patch(m, all, 32)).ok());
  EXPECT_EQ(copy, m);
  // An all-unknown 32 x 32 tile is 16 bytes: 1024 cells in runs of 64.
  EXPECT_EQ(encode_patch(m, {{0, 0}}, 32).tiles[0].bytes.size(), 16u);
}

TEST(MapCodec, MalformedPatchesAreRefusedWhole) {
  OccupancyMap m(GridGeometry{64, 64, 0.1, {0, 0}});
  OccupancyMap source = m;
  source.set({1, 1}, CellState::kOccupied);
  MapPatch p = encode_patch(source, {{0, 0}, {1, 1}}, 32);
  MapPatch outside = p;
  outside.tiles[1].tile = {2, 0};
  EXPECT_EQ(apply_patch(m, outside).error().code, ErrorCode::kOutOfRange);
  MapPatch truncated = p;
  truncated.tiles[1].bytes.pop_back();
  EXPECT_EQ(apply_patch(m, truncated).error().code, ErrorCode::kParseError);
  MapPatch bad_state = p;
  bad_state.tiles[1].bytes[0] = 0xC0;  // state 3 does not exist
  EXPECT_FALSE(apply_patch(m, bad_state).ok());
  MapPatch zero = p;
  zero.tile_size = 0;
  EXPECT_FALSE(apply_patch(m, zero).ok());
  EXPECT_EQ(m, OccupancyMap(m.geometry()));  // the first, valid tile was not applied either
  MapSnapshot s = encode_snapshot(source);
  s.bytes.push_back(0x00);
  EXPECT_FALSE(decode_snapshot(s).ok());
}

}  // namespace
}  // namespace comap::mapping
