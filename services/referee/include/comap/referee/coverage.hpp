#pragma once
// Coverage: the explored share of a scene's explorable floor (paper 5.1),
// the number an episode is judged by. The in-process episode measures it on
// its mapper's map, the simulator service on its replica of the fused map.

#include "comap/core/occupancy_map.hpp"
#include "comap/core/scene.hpp"

namespace comap::referee {

struct Coverage {
  double explored_m2{0};    ///< every explored cell of the map, explorable or not
  double explorable_m2{0};  ///< the scene's ground truth (Scene::explorable)
  double covered_m2{0};     ///< explored cells of the explorable floor
  double percent{0};        ///< covered / explorable, 0..100; 0 for a scene with no explorable floor
};

/// Coverage of `scene` by `map`. The map must be aligned with scene.grid
/// (same resolution, origins a whole number of cells apart: Scene::map_geometry
/// makes such a map); scene cells outside the map count as unexplored.
/// Throws comap::Exception (kInvalidArgument) naming both grids otherwise.
Coverage coverage(const OccupancyMap& map, const Scene& scene);

}  // namespace comap::referee
