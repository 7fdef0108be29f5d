#include "comap/core/map_codec.hpp"

#include <algorithm>
#include <string>

namespace comap {
namespace {

constexpr int kMaxRun = 64;

std::uint8_t state_of(const OccupancyMap& m, Cell c) { return static_cast<std::uint8_t>(m.state(c)); }

/// Appends the run-length code of the cells of rectangle [x0, x1) x [y0, y1).
void encode_rect(const OccupancyMap& m, int x0, int y0, int x1, int y1, std::vector<std::uint8_t>& out) {
  int run = 0;
  std::uint8_t state = 0;
  for (int y = y0; y < y1; ++y)
    for (int x = x0; x < x1; ++x) {
      const std::uint8_t s = state_of(m, {x, y});
      if (run > 0 && (s != state || run == kMaxRun)) {
        out.push_back(static_cast<std::uint8_t>(state << 6 | (run - 1)));
        run = 0;
      }
      state = s;
      ++run;
    }
  if (run > 0) out.push_back(static_cast<std::uint8_t>(state << 6 | (run - 1)));
}

/// Decodes into `states` (row-major for the rectangle); false if the bytes do not fit exactly.
bool decode_rect(const std::vector<std::uint8_t>& bytes, std::size_t cells, std::vector<std::uint8_t>& states) {
  states.clear();
  states.reserve(cells);
  for (std::uint8_t b : bytes) {
    const std::uint8_t s = b >> 6;
    const int run = (b & 0x3F) + 1;
    if (s > 2 || states.size() + run > cells) return false;
    states.insert(states.end(), run, s);
  }
  return states.size() == cells;
}

void write_rect(OccupancyMap& m, int x0, int y0, int x1, int y1, const std::vector<std::uint8_t>& states) {
  std::size_t i = 0;
  for (int y = y0; y < y1; ++y)
    for (int x = x0; x < x1; ++x) m.set({x, y}, static_cast<CellState>(states[i++]));
}

}  // namespace

std::size_t MapPatch::byte_size() const {
  std::size_t n = 0;
  for (const auto& t : tiles) n += t.bytes.size() + 4;
  return n;
}

MapPatch encode_patch(const OccupancyMap& map, const std::vector<Cell>& tiles, int tile_size) {
  MapPatch p;
  p.tile_size = tile_size;
  const auto& g = map.geometry();
  for (const Cell& t : tiles) {
    EncodedTile e{t, {}};
    encode_rect(map, t.x * tile_size, t.y * tile_size, std::min(g.width, (t.x + 1) * tile_size),
                std::min(g.height, (t.y + 1) * tile_size), e.bytes);
    p.tiles.push_back(std::move(e));
  }
  return p;
}

Result<void> apply_patch(OccupancyMap& map, const MapPatch& patch) {
  const auto& g = map.geometry();
  const int ts = patch.tile_size;
  if (ts <= 0) return make_error(ErrorCode::kInvalidArgument, "map patch: tile size must be > 0, got " + std::to_string(ts));
  // Decode everything first: a bad tile must not leave the map half updated.
  std::vector<std::vector<std::uint8_t>> decoded(patch.tiles.size());
  for (std::size_t i = 0; i < patch.tiles.size(); ++i) {
    const Cell t = patch.tiles[i].tile;
    if (t.x < 0 || t.y < 0 || t.x * ts >= g.width || t.y * ts >= g.height)
      return make_error(ErrorCode::kOutOfRange, "map patch: tile (" + std::to_string(t.x) + ", " + std::to_string(t.y) +
                                                    ") lies outside the map");
    const std::size_t cells = static_cast<std::size_t>(std::min(g.width, (t.x + 1) * ts) - t.x * ts) *
                              static_cast<std::size_t>(std::min(g.height, (t.y + 1) * ts) - t.y * ts);
    if (!decode_rect(patch.tiles[i].bytes, cells, decoded[i]))
      return make_error(ErrorCode::kParseError, "map patch: tile (" + std::to_string(t.x) + ", " + std::to_string(t.y) +
                                                    ") does not decode to its " + std::to_string(cells) + " cells");
  }
  for (std::size_t i = 0; i < patch.tiles.size(); ++i) {
    const Cell t = patch.tiles[i].tile;
    write_rect(map, t.x * ts, t.y * ts, std::min(g.width, (t.x + 1) * ts), std::min(g.height, (t.y + 1) * ts),
               decoded[i]);
  }
  return {};
}

MapSnapshot encode_snapshot(const OccupancyMap& map) {
  MapSnapshot s;
  s.geometry = map.geometry();
  encode_rect(map, 0, 0, s.geometry.width, s.geometry.height, s.bytes);
  return s;
}

Result<OccupancyMap> decode_snapshot(const MapSnapshot& snapshot) {
  const auto& g = snapshot.geometry;
  if (g.width <= 0 || g.height <= 0 || g.width > 65535 || g.height > 65535 || !(g.resolution > 0))
    return make_error(ErrorCode::kInvalidArgument, "map snapshot: bad geometry " + std::to_string(g.width) + " x " +
                                                       std::to_string(g.height));
  std::vector<std::uint8_t> states;
  if (!decode_rect(snapshot.bytes, g.cell_count(), states))
    return make_error(ErrorCode::kParseError, "map snapshot: bytes do not decode to its " +
                                                  std::to_string(g.cell_count()) + " cells");
  OccupancyMap m(g);
  write_rect(m, 0, 0, g.width, g.height, states);
  return m;
}

}  // namespace comap
