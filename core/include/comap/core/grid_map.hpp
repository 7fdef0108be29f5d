#pragma once
// Regular 2-D grids over the world plane.
//
// Frame convention (used by every library): cell (x, y) covers the square
// [origin.x + x*res, origin.x + (x+1)*res) x [origin.y + y*res, origin.y + (y+1)*res);
// cell x grows with world x, cell y with world y, and storage is row-major
// with index y * width + x. Images drawn from a grid flip y so north is up.

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

#include "comap/core/pose2.hpp"

namespace comap {

struct Cell {
  int x{0};
  int y{0};
  friend bool operator==(Cell, Cell) = default;
};

/// Size, resolution and placement of a grid; shared by all grids of one map.
struct GridGeometry {
  int width{0};            ///< cells along world x
  int height{0};           ///< cells along world y
  double resolution{0.1};  ///< metres per cell side
  Point2 origin{};         ///< world position of the outer corner of cell (0, 0)

  /// Throws std::invalid_argument unless the sizes and resolution are positive and finite.
  void check() const {
    if (width <= 0 || height <= 0)
      throw std::invalid_argument("grid size must be positive, got " + std::to_string(width) + " x " +
                                  std::to_string(height));
    if (!(resolution > 0.0) || !std::isfinite(resolution))
      throw std::invalid_argument("grid resolution must be > 0, got " + std::to_string(resolution));
    if (!std::isfinite(origin.x) || !std::isfinite(origin.y))
      throw std::invalid_argument("grid origin must be finite");
  }

  std::size_t cell_count() const { return static_cast<std::size_t>(width) * static_cast<std::size_t>(height); }
  double cell_area() const { return resolution * resolution; }
  double width_m() const { return width * resolution; }
  double height_m() const { return height * resolution; }

  bool contains(Cell c) const { return c.x >= 0 && c.y >= 0 && c.x < width && c.y < height; }
  std::size_t index(Cell c) const { return static_cast<std::size_t>(c.y) * width + c.x; }
  Cell cell_of_index(std::size_t i) const { return {static_cast<int>(i % width), static_cast<int>(i / width)}; }

  /// The cell containing a world point; may lie outside the grid (check with contains()).
  Cell world_to_cell(Point2 p) const {
    return {static_cast<int>(std::floor((p.x - origin.x) / resolution)),
            static_cast<int>(std::floor((p.y - origin.y) / resolution))};
  }
  /// The world position of a cell's centre.
  Point2 cell_center(Cell c) const {
    return {origin.x + (c.x + 0.5) * resolution, origin.y + (c.y + 0.5) * resolution};
  }

  friend bool operator==(const GridGeometry&, const GridGeometry&) = default;
};

/// A grid of values of type T with its geometry. A plain value type: copyable, comparable.
template <class T>
class GridMap {
 public:
  GridMap() = default;
  explicit GridMap(const GridGeometry& geometry, T fill = T{}) : geometry_(geometry) {
    geometry_.check();
    data_.assign(geometry_.cell_count(), fill);
  }

  const GridGeometry& geometry() const { return geometry_; }
  int width() const { return geometry_.width; }
  int height() const { return geometry_.height; }
  double resolution() const { return geometry_.resolution; }
  bool contains(Cell c) const { return geometry_.contains(c); }

  T& operator()(int x, int y) { return data_[static_cast<std::size_t>(y) * geometry_.width + x]; }
  const T& operator()(int x, int y) const { return data_[static_cast<std::size_t>(y) * geometry_.width + x]; }
  T& operator[](Cell c) { return (*this)(c.x, c.y); }
  const T& operator[](Cell c) const { return (*this)(c.x, c.y); }

  /// Bounds-checked access; throws std::out_of_range naming the cell.
  T& at(Cell c) { return data_[checked_index(c)]; }
  const T& at(Cell c) const { return data_[checked_index(c)]; }

  void fill(const T& v) { std::fill(data_.begin(), data_.end(), v); }
  std::vector<T>& data() { return data_; }
  const std::vector<T>& data() const { return data_; }

  friend bool operator==(const GridMap&, const GridMap&) = default;

 private:
  std::size_t checked_index(Cell c) const {
    if (!geometry_.contains(c))
      throw std::out_of_range("cell (" + std::to_string(c.x) + ", " + std::to_string(c.y) + ") outside a " +
                              std::to_string(geometry_.width) + " x " + std::to_string(geometry_.height) + " grid");
    return geometry_.index(c);
  }

  GridGeometry geometry_{};
  std::vector<T> data_;
};

/// Calls f(cell) for every cell of the grid whose centre lies within
/// `radius` of `centre` (a robot's footprint, for example).
template <class F>
void for_each_cell_in_disc(const GridGeometry& g, Point2 centre, double radius, F&& f) {
  const Cell lo = g.world_to_cell({centre.x - radius, centre.y - radius});
  const Cell hi = g.world_to_cell({centre.x + radius, centre.y + radius});
  for (int y = std::max(lo.y, 0); y <= std::min(hi.y, g.height - 1); ++y)
    for (int x = std::max(lo.x, 0); x <= std::min(hi.x, g.width - 1); ++x)
      if ((g.cell_center({x, y}) - centre).norm() <= radius) f(Cell{x, y});
}

/// Offsets (dx, dy) of the cells whose square comes closer than `radius` to
/// the centre of cell (0, 0): the cells a disc of that radius centred on a
/// cell centre touches. Used to inflate obstacles by a robot's radius.
inline std::vector<Cell> disc_stencil(double radius, double resolution) {
  std::vector<Cell> stencil;
  const int reach = static_cast<int>(std::ceil(radius / resolution)) + 1;
  for (int dy = -reach; dy <= reach; ++dy)
    for (int dx = -reach; dx <= reach; ++dx) {
      const double nx = std::max(0.0, (std::abs(dx) - 0.5) * resolution);
      const double ny = std::max(0.0, (std::abs(dy) - 0.5) * resolution);
      if (nx * nx + ny * ny < radius * radius) stencil.push_back({dx, dy});
    }
  return stencil;
}

}  // namespace comap
