#pragma once
// A scene named on a command line: a procedural preset with an optional
// seed ("mp3d-middle:4") or a ROS map_server file ("floor.yaml").

#include <functional>
#include <string>
#include <vector>

#include "comap/core/config.hpp"
#include "comap/core/scene.hpp"

namespace comap::sim {

/// A scene to run on: built on demand, so that specs are checked first and
/// big scenes are not all held at once.
struct SceneSource {
  std::string name;                  ///< "gibson-middle:17", or the map's name (see load_ros_map)
  std::function<Scene()> build;
  std::string spec;                  ///< what it was resolved from, for messages
};

/// Resolves NAME (a preset with an optional ":seed", seed 1 if none) or
/// PATH.yaml (a ROS map_server file). Throws comap::Exception naming the valid
/// presets for an unknown name, the file for an unreadable one, and what is
/// expected for a path that is not a .yaml file (a map's image, say).
SceneSource resolve_scene(const std::string& spec, const Config& config);

/// Scenes of one run must differ in name: a name labels a table column and
/// a figure's file. Throws comap::Exception naming both specs of the first
/// name taken twice (or the spec given twice).
void check_unique_scene_names(const std::vector<SceneSource>& scenes);

}  // namespace comap::sim
