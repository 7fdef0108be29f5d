#include "comap/referee/coverage.hpp"

#include <cmath>
#include <cstdio>

#include "comap/core/result.hpp"

namespace comap::referee {

Coverage coverage(const OccupancyMap& map, const Scene& scene) {
  const auto& mg = map.geometry();
  const auto& sg = scene.grid;
  const double dx = (sg.origin.x - mg.origin.x) / mg.resolution, dy = (sg.origin.y - mg.origin.y) / mg.resolution;
  const int ox = static_cast<int>(std::lround(dx)), oy = static_cast<int>(std::lround(dy));
  if (std::abs(mg.resolution - sg.resolution) > 1e-9 || std::abs(dx - ox) > 1e-6 || std::abs(dy - oy) > 1e-6) {
    char what[256];
    std::snprintf(what, sizeof what,
                  "coverage of scene '%s': the map (%.4g m cells, origin %.4f, %.4f) is not aligned with the "
                  "scene's grid (%.4g m cells, origin %.4f, %.4f)",
                  scene.name.c_str(), mg.resolution, mg.origin.x, mg.origin.y, sg.resolution, sg.origin.x,
                  sg.origin.y);
    throw Exception(ErrorCode::kInvalidArgument, what);
  }
  Coverage c;
  c.explored_m2 = map.explored_area_m2();
  std::size_t explorable = 0, covered = 0;
  for (int y = 0; y < sg.height; ++y)
    for (int x = 0; x < sg.width; ++x) {
      if (!scene.explorable(x, y)) continue;
      ++explorable;
      const Cell m{x + ox, y + oy};
      covered += mg.contains(m) && map.explored()[m];
    }
  c.explorable_m2 = explorable * sg.cell_area();
  c.covered_m2 = covered * sg.cell_area();
  c.percent = explorable ? 100.0 * covered / explorable : 0.0;
  return c;
}

}  // namespace comap::referee
