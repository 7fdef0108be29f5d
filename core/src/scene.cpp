#include "comap/core/scene.hpp"

#include <algorithm>
#include <cmath>
#include <string>

#include "comap/core/config.hpp"
#include "comap/core/result.hpp"

namespace comap {

GridGeometry Scene::map_geometry(int size_cells) const {
  const bool fit = size_cells == 0;
  const int width = fit ? std::max(kPaperMapCells, grid.width) : size_cells;
  const int height = fit ? std::max(kPaperMapCells, grid.height) : size_cells;
  const std::string extent = std::to_string(grid.width) + " x " + std::to_string(grid.height) + " cells (" +
                             format_number(std::round(grid.width_m() * 10) / 10) + " x " +
                             format_number(std::round(grid.height_m() * 10) / 10) + " m)";
  if (!fit && (grid.width > size_cells || grid.height > size_cells))
    throw Exception(ErrorCode::kInvalidArgument,
                    "scene '" + name + "' spans " + extent + ", more than the " + std::to_string(size_cells) + " x " +
                        std::to_string(size_cells) + " map of map.size_cells = " + std::to_string(size_cells) +
                        "; set map.size_cells to 0 to fit the scene, or crop a floor plan (--crop)");
  if (width > kMaxMapCells || height > kMaxMapCells)
    throw Exception(ErrorCode::kInvalidArgument, "scene '" + name + "' spans " + extent + ", more than the largest map (" +
                                                     std::to_string(kMaxMapCells) + " cells a side)");
  // Centre the map on the scene's raster, offset by a whole number of cells.
  const int off_x = (width - grid.width) / 2;
  const int off_y = (height - grid.height) / 2;
  return GridGeometry{width, height, grid.resolution,
                      {grid.origin.x - off_x * grid.resolution, grid.origin.y - off_y * grid.resolution}};
}

}  // namespace comap
