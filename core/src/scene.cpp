#include "comap/core/scene.hpp"

#include <cmath>

namespace comap {

GridGeometry Scene::map_geometry(int size_cells) const {
  // Centre the map on the scene's raster, offset by a whole number of cells.
  const int off_x = (size_cells - grid.width) / 2;
  const int off_y = (size_cells - grid.height) / 2;
  return GridGeometry{size_cells, size_cells, grid.resolution,
                      {grid.origin.x - off_x * grid.resolution, grid.origin.y - off_y * grid.resolution}};
}

}  // namespace comap
