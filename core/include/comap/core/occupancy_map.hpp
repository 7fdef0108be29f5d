#pragma once
// The map the fleet builds: two channels over one grid, as in the paper
// (section 5.1): `explored` (the cell has been seen) and `occupied` (an
// obstacle was seen in it). A cell is unknown until explored; an explored
// cell is occupied or free.

#include <cstdint>

#include "comap/core/grid_map.hpp"

namespace comap {

enum class CellState : std::uint8_t { kUnknown = 0, kFree = 1, kOccupied = 2 };

const char* to_string(CellState s);

class OccupancyMap {
 public:
  OccupancyMap() = default;
  explicit OccupancyMap(const GridGeometry& geometry);
  /// The paper's map: size x size cells of `resolution` metres, centred on `center`.
  static OccupancyMap centered(int size_cells, double resolution, Point2 center = {});

  const GridGeometry& geometry() const { return explored_.geometry(); }

  CellState state(Cell c) const {
    if (!explored_[c]) return CellState::kUnknown;
    return occupied_[c] ? CellState::kOccupied : CellState::kFree;
  }
  bool is_unknown(Cell c) const { return !explored_[c]; }
  bool is_free(Cell c) const { return explored_[c] && !occupied_[c]; }
  bool is_occupied(Cell c) const { return explored_[c] && occupied_[c]; }

  void set(Cell c, CellState s) {
    explored_[c] = s != CellState::kUnknown;
    occupied_[c] = s == CellState::kOccupied;
  }

  /// Raw channels (1 = set, 0 = not), for fusion code and encoders.
  GridMap<std::uint8_t>& explored() { return explored_; }
  GridMap<std::uint8_t>& occupied() { return occupied_; }
  const GridMap<std::uint8_t>& explored() const { return explored_; }
  const GridMap<std::uint8_t>& occupied() const { return occupied_; }

  std::size_t explored_cells() const;
  /// Explored area in m² (the numerator of the paper's coverage).
  double explored_area_m2() const { return explored_cells() * geometry().cell_area(); }

  friend bool operator==(const OccupancyMap&, const OccupancyMap&) = default;

 private:
  GridMap<std::uint8_t> explored_;
  GridMap<std::uint8_t> occupied_;
};

}  // namespace comap
