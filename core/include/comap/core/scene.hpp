#pragma once
// A static indoor scene: axis-aligned boxes standing on the floor plane z = 0
// (walls, furniture parts, table tops), plus what the simulator and the
// evaluation need to know about it. Scenes come from the procedural generator
// or from a ROS map_server file (comap::sim); this is the plain data.

#include <string>
#include <vector>

#include "comap/core/grid_map.hpp"

namespace comap {

/// An axis-aligned box in world coordinates (metres). z is height above the floor.
struct Box {
  double min_x{0}, min_y{0}, min_z{0};
  double max_x{0}, max_y{0}, max_z{0};
  friend bool operator==(const Box&, const Box&) = default;
};

struct Scene {
  std::string name;
  std::vector<Box> boxes;
  /// The raster every grid of this scene uses (cell size = the map's, 10 cm by
  /// default), covering the scene with a margin. The occupancy map is placed
  /// so that its cells coincide with these cells.
  GridGeometry grid;
  /// Cells where a robot may be spawned: body-free and in the scene's main
  /// connected region (1), elsewhere 0. Built with the scene.
  GridMap<std::uint8_t> spawn_region;
  /// Ground-truth explorable floor (1 = explorable): the denominator of coverage.
  /// See docs/simulator.md for the exact definition.
  GridMap<std::uint8_t> explorable;
  double explorable_area_m2{0.0};

  /// The map grid centred on this scene, aligned with `grid` so that scene
  /// cells and map cells coincide. `size_cells` is map.size_cells: 0 fits the
  /// scene (max(480, grid.width) x max(480, grid.height) cells), N > 0 gives
  /// N x N. Throws comap::Exception naming the scene and both sizes when the
  /// scene is larger than an N x N map or than kMaxMapCells a side.
  GridGeometry map_geometry(int size_cells) const;
};

}  // namespace comap
