#include "comap/referee/coverage.hpp"

#include <cmath>
#include <cstdio>

#include "comap/core/result.hpp"

namespace comap::referee {

namespace {

/// The scene grid's offset on the map's, in cells; throws when the two are not aligned.
Cell scene_offset(const OccupancyMap& map, const Scene& scene) {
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
  return {ox, oy};
}

/// The numbers from the counts, one formula for coverage() and the meter
/// alike, so that the two agree to the bit.
Coverage from_counts(std::size_t explored, double map_cell_area, std::size_t explorable, std::size_t covered,
                     double scene_cell_area) {
  Coverage c;
  c.explored_m2 = explored * map_cell_area;
  c.explorable_m2 = explorable * scene_cell_area;
  c.covered_m2 = covered * scene_cell_area;
  c.percent = explorable ? 100.0 * covered / explorable : 0.0;
  return c;
}

}  // namespace

Coverage coverage(const OccupancyMap& map, const Scene& scene) {
  const auto& mg = map.geometry();
  const auto& sg = scene.grid;
  const auto [ox, oy] = scene_offset(map, scene);
  std::size_t explorable = 0, covered = 0;
  for (int y = 0; y < sg.height; ++y)
    for (int x = 0; x < sg.width; ++x) {
      if (!scene.explorable(x, y)) continue;
      ++explorable;
      const Cell m{x + ox, y + oy};
      covered += mg.contains(m) && map.explored()[m];
    }
  return from_counts(map.explored_cells(), mg.cell_area(), explorable, covered, sg.cell_area());
}

CoverageMeter::CoverageMeter(const OccupancyMap& map, const Scene& scene)
    : explorable_(map.geometry(), 0), cell_area_(scene.grid.cell_area()) {
  const auto& sg = scene.grid;
  const auto [ox, oy] = scene_offset(map, scene);
  for (int y = 0; y < sg.height; ++y)
    for (int x = 0; x < sg.width; ++x) {
      if (!scene.explorable(x, y)) continue;
      ++explorable_cells_;  // scene cells outside the map count too, as unexplored
      const Cell m{x + ox, y + oy};
      if (explorable_.contains(m)) explorable_[m] = 1;
    }
  explored_ = map.explored_cells();
  const auto& e = map.explored().data();
  const auto& f = explorable_.data();
  for (std::size_t i = 0; i < e.size(); ++i) covered_ += e[i] && f[i];
  update();
}

void CoverageMeter::add(const std::vector<Cell>& newly_explored) {
  explored_ += newly_explored.size();
  for (const Cell& c : newly_explored) covered_ += explorable_[c];
  update();
}

void CoverageMeter::update() {
  coverage_ = from_counts(explored_, explorable_.geometry().cell_area(), explorable_cells_, covered_, cell_area_);
}

}  // namespace comap::referee
