#pragma once
// Coverage: the explored share of a scene's explorable floor (paper 5.1),
// the number an episode is judged by. The in-process episode measures it on
// its mapper's map, the simulator service on its replica of the fused map.

#include <cstdint>
#include <vector>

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

/// coverage() kept up to date from the cells a map newly explored, instead of
/// counting the whole scene every step: the same numbers, for a map whose
/// explored cells only grow (a Mapper's: Mapper::take_newly_explored).
class CoverageMeter {
 public:
  /// Counts `map` as it is now; throws as coverage() does.
  CoverageMeter(const OccupancyMap& map, const Scene& scene);
  /// Cells of the map (its own coordinates) explored since, each once.
  void add(const std::vector<Cell>& newly_explored);
  const Coverage& coverage() const { return coverage_; }

 private:
  void update();

  GridMap<std::uint8_t> explorable_;  ///< the scene's explorable floor on the map's grid
  double cell_area_{0};
  std::size_t explorable_cells_{0}, explored_{0}, covered_{0};
  Coverage coverage_;
};

}  // namespace comap::referee
