#pragma once
// A scene named on a command line: a procedural preset with an optional
// seed ("mp3d-middle:4") or a ROS map_server file ("floor.yaml").

#include <functional>
#include <string>

#include "comap/core/config.hpp"
#include "comap/core/scene.hpp"

namespace comap::sim {

/// A scene to run on: built on demand, so that specs are checked first and
/// big scenes are not all held at once.
struct SceneSource {
  std::string name;                  ///< "gibson-middle:17" or the map's folder name
  std::function<Scene()> build;
};

/// Resolves NAME (a preset with an optional ":seed", seed 1 if none) or
/// PATH.yaml (a ROS map_server file). Throws comap::Exception naming the valid
/// presets for an unknown name, or the file for an unreadable one.
SceneSource resolve_scene(const std::string& spec, const Config& config);

}  // namespace comap::sim
