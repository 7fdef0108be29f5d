#pragma once
// Frontiers: where the known and the unknown meet (paper 5.1; authors' code
// for the clearance and the node spacing).
//
// A frontier cell is a free cell with an unknown 4-neighbour, farther than
// `frontier_clearance_m` (20 cm) from every occupied cell. Clusters are its
// 8-connected components. Nodes, the candidates a global planner chooses
// among, are one per block of `frontier_node_spacing_m` (40 cm = 4 x 4
// cells) holding frontier cells, as in the authors' pooled 120 x 120 map.

#include <vector>

#include "comap/core/config.hpp"
#include "comap/core/occupancy_map.hpp"

namespace comap::mapping {

struct FrontierCluster {
  int id{0};
  int size{0};       ///< cells
  Point2 centroid;   ///< world, metres
};

struct FrontierNode {
  Cell block;        ///< index in the pooled grid
  Cell cell;         ///< the block's centre cell at full resolution
  Point2 position;   ///< world position of that cell's centre
  int cluster{0};    ///< the cluster of the block's first frontier cell
};

struct Frontiers {
  GridMap<std::uint8_t> cells;  ///< 1 on frontier cells
  GridMap<int> labels;          ///< cluster id + 1 on frontier cells, 0 elsewhere
  std::vector<FrontierCluster> clusters;
  std::vector<FrontierNode> nodes;  ///< row-major order of the pooled grid
};

/// Extracts frontiers from `map` (use the mapper's static map: robots are not walls).
Frontiers extract_frontiers(const OccupancyMap& map, const MappingConfig& config = {});

}  // namespace comap::mapping
