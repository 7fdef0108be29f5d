// comap-scene: builds a scene (a procedural preset with a seed, or a ROS
// map_server file), prints its numbers, and writes a top-view PNG with
// robots spawned the way an episode spawns them.
//   comap-scene gibson-middle:17 --out scene.png --robots 3
//   comap-scene path/to/map.yaml --out map.png --depth first-robot-depth.png
#include <CLI/CLI.hpp>

#include <cstdio>
#include <filesystem>

#include "comap/core/version.hpp"
#include "comap/core/result.hpp"
#include "comap/sim/fleet_sim.hpp"
#include "comap/sim/map_loader.hpp"
#include "comap/sim/scene_generator.hpp"
#include "comap/sim/scene_image.hpp"

using namespace comap;

int main(int argc, char** argv) {
  CLI::App app{"comap-scene: build a comap scene, print its numbers and draw it"};
  // Every option's default in --help; set before the options are added.
  app.option_defaults()->always_capture_default();
  app.set_version_flag("--version", comap::version_line("comap-scene"));
  std::string spec, out = "scene.png", depth_out;
  int robots = 3, scale = 3;
  std::uint64_t seed = 1;
  bool crop = false;
  app.add_option("scene", spec,
                 "NAME[:SEED] (NAME: " + CLI::detail::join(sim::scene_preset_names(), ", ") + ") or PATH.yaml")
      ->required();
  app.add_option("--out", out, "PNG to write");
  app.add_option("--robots", robots, "robots to spawn in the picture")->check(CLI::Range(0, 64));
  app.add_option("--seed", seed, "seed for the spawns")
      ->check(CLI::Validator([](std::string& text) { return seed_problem(text); }, "SEED"));
  app.add_option("--scale", scale, "pixels per 10 cm cell")->check(CLI::Range(1, 8));
  app.add_option("--depth", depth_out, "also write the first robot's depth image to this PNG");
  app.add_flag("--crop", crop, "crop a map larger than 48 x 48 m to its centre");
  CLI11_PARSE(app, argc, argv);
  try {
    // Both only act on spawned robots: with none, say so rather than write nothing.
    if (robots == 0 && !depth_out.empty())
      throw Exception(ErrorCode::kInvalidArgument, "--depth draws the first robot's view, but --robots is 0");
    if (robots == 0 && app.count("--seed"))
      throw Exception(ErrorCode::kInvalidArgument, "--seed seeds the robots' spawns, but --robots is 0");
    Scene scene;
    if (spec.ends_with(".yaml") || std::filesystem::exists(spec)) {
      sim::MapLoadOptions options;
      options.crop = crop;
      scene = sim::load_ros_map(spec, {}, {}, options);
    } else {
      const auto colon = spec.find(':');
      const std::uint64_t scene_seed =
          colon == std::string::npos ? 0 : parse_seed(spec.substr(colon + 1), "scene '" + spec + "'");
      scene = sim::generate_scene(spec.substr(0, colon), scene_seed);
    }
    Config config;
    config.seed = seed;
    sim::FleetSim fleet(scene, config);
    std::vector<Pose2> poses;
    for (int i = 0; i < robots; ++i) poses.push_back(fleet.robot(fleet.add_robot().value())->pose);
    sim::write_scene_png(scene, out, poses, config.robot.radius_m, scale);
    if (!depth_out.empty() && robots > 0) sim::write_depth_png(fleet.observe().front().depth, fleet.camera(), depth_out);
    std::printf("%s: %.1f m² explorable floor, %zu boxes, %.1f x %.1f m; wrote %s\n", scene.name.c_str(),
                scene.explorable_area_m2, scene.boxes.size(), scene.grid.width_m(), scene.grid.height_m(), out.c_str());
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "comap-scene: %s\n", e.what());
    return 1;
  }
}
