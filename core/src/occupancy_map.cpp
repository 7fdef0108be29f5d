#include "comap/core/occupancy_map.hpp"

#include <algorithm>

namespace comap {

const char* to_string(CellState s) {
  switch (s) {
    case CellState::kUnknown: return "unknown";
    case CellState::kFree: return "free";
    case CellState::kOccupied: return "occupied";
  }
  return "invalid";
}

OccupancyMap::OccupancyMap(const GridGeometry& geometry) : explored_(geometry, 0), occupied_(geometry, 0) {}

OccupancyMap OccupancyMap::centered(int size_cells, double resolution, Point2 center) {
  const double half = 0.5 * size_cells * resolution;
  return OccupancyMap(GridGeometry{size_cells, size_cells, resolution, {center.x - half, center.y - half}});
}

std::size_t OccupancyMap::explored_cells() const {
  const auto& d = explored_.data();
  return static_cast<std::size_t>(std::count_if(d.begin(), d.end(), [](std::uint8_t v) { return v != 0; }));
}

}  // namespace comap
