#pragma once
// The map on the wire: the square tiles that changed at a step, and whole
// snapshots for late joiners. Cells are run-length coded by state: each byte
// is (state << 6) | (run - 1), state 0 unknown, 1 free, 2 occupied, runs of
// 1..64 cells in row-major order (a tile is clipped at the map's edge). The
// decoder rebuilds a map identical to the encoder's. "rle2" names this
// encoding in messages.

#include <cstdint>
#include <vector>

#include "comap/core/occupancy_map.hpp"
#include "comap/core/result.hpp"

namespace comap {

inline constexpr const char* kMapEncoding = "rle2";

struct EncodedTile {
  Cell tile;                        ///< tile index: cells [tile * size, (tile + 1) * size)
  std::vector<std::uint8_t> bytes;
};

struct MapPatch {
  int step{0};
  std::uint32_t version{0};
  int tile_size{32};
  std::vector<EncodedTile> tiles;
  std::size_t byte_size() const;  ///< payload bytes (tile bytes plus 4 for each tile's index)
};

struct MapSnapshot {
  int step{0};
  std::uint32_t version{0};
  GridGeometry geometry;
  std::vector<std::uint8_t> bytes;
};

MapPatch encode_patch(const OccupancyMap& map, const std::vector<Cell>& tiles, int tile_size);

/// Applies a patch; a malformed one (tile outside the map, bytes that do not
/// decode to exactly the tile's cells, an unknown state) is refused whole and
/// leaves the map as it was.
Result<void> apply_patch(OccupancyMap& map, const MapPatch& patch);

MapSnapshot encode_snapshot(const OccupancyMap& map);
Result<OccupancyMap> decode_snapshot(const MapSnapshot& snapshot);

}  // namespace comap
