#pragma once
// Scenes from ROS map_server files: a YAML file (image, resolution, origin,
// negate, occupied_thresh, free_thresh, optional mode) and its PGM/PNG image.
//
// The image is resampled to the map's cell size: a cell is solid when more
// than half of its area is occupied or unknown (free area stays unbiased), or
// when it holds a piece of wall thinner than half a cell that no solid
// neighbour already stands for (so thin walls never open). Every solid cell
// becomes a wall of `wall_height_m`; unknown space is solid, as a simulated
// world built from a map must be.

#include <string>

#include "comap/core/config.hpp"
#include "comap/core/scene.hpp"

namespace comap::sim {

struct MapLoadOptions {
  double cell_size_m{0.1};
  double wall_height_m{2.5};
  int max_cells{480};  ///< the map's side: larger known areas are refused ...
  bool crop{false};    ///< ... unless cropping to the central max_cells is asked for
};

/// Throws comap::Exception naming the file and the field for a missing or
/// corrupt image, a missing or bad field, or a map larger than the map grid.
/// The image's header is checked before decoding: an image of more than 10^8
/// pixels, or shorter than its header says, is refused with its file and size.
/// The scene is named by scene_name_of_map().
Scene load_ros_map(const std::string& yaml_path, const RobotConfig& robot = {}, const MappingConfig& mapping = {},
                   const MapLoadOptions& options = {});

/// A map's scene name: its file's stem ("office.yaml" is "office"), except
/// that ROS's conventional "map.yaml" takes its folder's name
/// ("real/bookstore/map.yaml" is "bookstore").
std::string scene_name_of_map(const std::string& yaml_path);

/// Solid (1) / free (0) cells of a scene built from a map, as boxes: each row
/// run of solid cells, merged with identical runs in the rows above.
std::vector<Box> boxes_from_solid_cells(const GridMap<std::uint8_t>& solid, double height);

}  // namespace comap::sim
