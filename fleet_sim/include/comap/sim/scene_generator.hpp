#pragma once
// Procedural indoor scenes: a rectangular building cut into rooms by
// recursive splits, every split wall with a door (so every room is reachable),
// a corridor in the larger presets, and furniture of different heights
// (cabinets, shelves, beds, chairs, and tables whose tops overhang on four legs).
//
// Presets match the paper's scene-size bins by explorable floor area:
//   gibson-small  < 35 m²      gibson-middle 35-70 m²    gibson-large > 70 m²
//   mp3d-small    < 100 m²     mp3d-middle  100-300 m²   mp3d-large   > 300 m² (to ~1000)
// Every scene fits the 48 x 48 m map. The same (preset, seed) gives the same scene.

#include <cstdint>
#include <string>
#include <vector>

#include "comap/core/config.hpp"
#include "comap/core/scene.hpp"

namespace comap::sim {

struct ScenePreset {
  std::string name;
  double min_area_m2;      ///< the bin this preset's scenes land in (explorable floor)
  double max_area_m2;
  double max_room_area_m2; ///< rooms are split until smaller than about this
  bool corridor;           ///< the first split becomes a corridor
};

/// Every preset, in the paper's order.
const std::vector<ScenePreset>& scene_presets();
/// Their names, in the same order.
std::vector<std::string> scene_preset_names();

/// The preset called `name`; throws comap::Exception listing the valid names otherwise.
const ScenePreset& find_scene_preset(const std::string& name);

/// Generates the scene for (preset, seed), with ground truth computed for
/// `robot` and `mapping`. Deterministic.
Scene generate_scene(const std::string& preset, std::uint64_t seed, const RobotConfig& robot = {},
                     const MappingConfig& mapping = {}, double resolution_m = 0.1);

}  // namespace comap::sim
