#include "comap/sim/scene_source.hpp"

#include <filesystem>

#include "comap/core/result.hpp"
#include "comap/sim/map_loader.hpp"
#include "comap/sim/scene_generator.hpp"

namespace comap::sim {

namespace fs = std::filesystem;

SceneSource resolve_scene(const std::string& spec, const Config& config) {
  if (spec.size() > 5 && (spec.ends_with(".yaml") || spec.ends_with(".yml"))) {
    if (!fs::is_regular_file(spec)) throw Exception(ErrorCode::kNotFound, "scene file '" + spec + "': no such file");
    // Load once now, so that a broken file fails before any episode runs.
    const Scene scene = load_ros_map(spec, config.robot, config.mapping, map_load_options(config.map));
    return {scene.name, [scene] { return scene; }};
  }
  const auto colon = spec.find(':');
  const std::string preset = spec.substr(0, colon);
  find_scene_preset(preset);  // throws, listing the valid names
  std::uint64_t seed = 1;
  if (colon != std::string::npos) {
    const std::string s = spec.substr(colon + 1);
    if (s.empty() || s.find_first_not_of("0123456789") != std::string::npos)
      throw Exception(ErrorCode::kInvalidArgument, "scene '" + spec + "': the seed after ':' must be a number");
    seed = std::stoull(s);
  }
  const std::string name = preset + ":" + std::to_string(seed);
  return {name, [preset, seed, config] { return generate_scene(preset, seed, config.robot, config.mapping); }};
}

}  // namespace comap::sim
