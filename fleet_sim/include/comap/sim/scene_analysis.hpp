#pragma once
// Rasters and ground truth derived from a scene's boxes.
//
// Definitions (docs/simulator.md says the same in words):
// - obstacle cell: a box overlaps the cell's interior and the height band
//   [floor_offset, robot height + head_offset], the band in which the mapper
//   marks obstacles (so a table top above the robot's head is no obstacle,
//   its legs are).
// - body-blocked cell: a box overlaps the cell and the height band
//   (0, robot height]: the robot's body would touch it.
// - body-free centre: a cell whose centre is farther than the robot radius
//   from every body-blocked cell's square.
// - spawn region: the largest 4-connected set of body-free centres.
// - explorable floor: every non-obstacle cell within `view_margin_m` of the
//   spawn region, measured as a path through non-obstacle cells (the floor a
//   robot reaches or sees right next to where it can drive: the strip along
//   walls, under tables, in nooks narrower than the body).

#include <cstdint>
#include <vector>

#include "comap/core/config.hpp"
#include "comap/core/scene.hpp"

namespace comap::sim {

/// 1 where a box overlaps the cell's interior and the open height band (z_lo, z_hi).
GridMap<std::uint8_t> rasterize(const std::vector<Box>& boxes, const GridGeometry& grid, double z_lo, double z_hi);

/// 1 where a disc of `radius` centred on the cell centre touches no blocked cell.
GridMap<std::uint8_t> body_free_centres(const GridMap<std::uint8_t>& blocked, double radius);

/// The largest 4-connected component of nonzero cells (1 inside, 0 elsewhere).
GridMap<std::uint8_t> largest_component(const GridMap<std::uint8_t>& mask);

/// Shortest 8-connected path lengths (metres) from the seed cells through
/// non-blocked cells, up to `max_distance` (infinity beyond and where unreached).
std::vector<double> path_distances(const GridMap<std::uint8_t>& seeds, const GridMap<std::uint8_t>& blocked,
                                   double max_distance);

/// Non-blocked cells within `max_distance` of a seed cell, through non-blocked cells (8-connected).
GridMap<std::uint8_t> grow_through_free(const GridMap<std::uint8_t>& seeds, const GridMap<std::uint8_t>& blocked,
                                        double max_distance);

struct GroundTruthOptions {
  double view_margin_m{0.5};
};

/// Fills scene.spawn_region, scene.explorable and scene.explorable_area_m2 from
/// scene.boxes and scene.grid.
void compute_ground_truth(Scene& scene, const RobotConfig& robot, const MappingConfig& mapping,
                          const GroundTruthOptions& options = {});

/// A scene from hand-made boxes: a grid aligned to whole cells covering the
/// boxes with `margin_cells` around them, and its ground truth. Everything
/// outside the boxes is open floor, so enclose the space you want explored.
Scene scene_from_boxes(std::string name, std::vector<Box> boxes, const RobotConfig& robot = {},
                       const MappingConfig& mapping = {}, double resolution_m = 0.1, int margin_cells = 5);

std::size_t count_nonzero(const GridMap<std::uint8_t>& m);

}  // namespace comap::sim
