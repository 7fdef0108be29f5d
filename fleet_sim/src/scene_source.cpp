#include "comap/sim/scene_source.hpp"

#include <filesystem>
#include <map>

#include "comap/core/result.hpp"
#include "comap/sim/map_loader.hpp"
#include "comap/sim/scene_generator.hpp"

namespace comap::sim {

namespace fs = std::filesystem;

namespace {

std::string preset_list() {
  std::string names;
  for (const auto& p : scene_presets()) names += (names.empty() ? "" : ", ") + p.name;
  return names;
}

/// A spec that names a file but not a .yaml one, e.g. the map's image.
bool looks_like_a_path(const std::string& spec) {
  const std::string head = spec.substr(0, spec.find(':'));
  return head.find('/') != std::string::npos || head.find('.') != std::string::npos || fs::exists(spec);
}

}  // namespace

SceneSource resolve_scene(const std::string& spec, const Config& config) {
  if (spec.size() > 5 && (spec.ends_with(".yaml") || spec.ends_with(".yml"))) {
    if (!fs::is_regular_file(spec)) throw Exception(ErrorCode::kNotFound, "scene file '" + spec + "': no such file");
    // Load once now, so that a broken file fails before any episode runs.
    const Scene scene = load_ros_map(spec, config.robot, config.mapping, map_load_options(config.map));
    return {scene.name, [scene] { return scene; }, spec};
  }
  if (looks_like_a_path(spec)) {
    const fs::path yaml = fs::path(spec).replace_extension(".yaml");
    throw Exception(ErrorCode::kInvalidArgument,
                    "scene '" + spec + "': expected a ROS map_server .yaml file (next to its image) or a preset " +
                        "NAME[:SEED] (presets: " + preset_list() + ")" +
                        (fs::is_regular_file(yaml) ? "; did you mean '" + yaml.string() + "'?" : ""));
  }
  const auto colon = spec.find(':');
  const std::string preset = spec.substr(0, colon);
  find_scene_preset(preset);  // throws, listing the valid names
  std::uint64_t seed = 1;
  if (colon != std::string::npos) {
    const std::string s = spec.substr(colon + 1);
    if (s.empty() || s.find_first_not_of("0123456789") != std::string::npos)
      throw Exception(ErrorCode::kInvalidArgument, "scene '" + spec + "': the seed after ':' must be a number");
    seed = parse_seed(s, "scene '" + spec + "'");  // digits only, but maybe more than 64 bits
  }
  const std::string name = preset + ":" + std::to_string(seed);
  return {name, [preset, seed, config] { return generate_scene(preset, seed, config.robot, config.mapping); }, spec};
}

void check_unique_scene_names(const std::vector<SceneSource>& scenes) {
  std::map<std::string, const SceneSource*> by_name;
  for (const auto& s : scenes) {
    const auto [it, fresh] = by_name.emplace(s.name, &s);
    if (fresh) continue;
    const std::string& first = it->second->spec;
    if (first == s.spec)
      throw Exception(ErrorCode::kInvalidArgument, "scene '" + s.spec + "' is given twice; each scene runs once");
    throw Exception(ErrorCode::kInvalidArgument,
                    "scenes '" + first + "' and '" + s.spec + "' are both named '" + s.name +
                        "': their table columns and figures would collide; rename one (a map is named after its "
                        "file, a map.yaml after its folder)");
  }
}

}  // namespace comap::sim
