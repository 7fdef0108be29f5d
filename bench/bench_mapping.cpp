// Mapping throughput against OctoMap (the anchor) on the same frames, frontier
// extraction time on a full 480 x 480 map, and bytes per step of map updates.
//   bench_mapping [scene-preset:seed] [steps] [map.png]
#include <octomap/octomap.h>

#include <cstdio>
#include <map>
#include <string>

#include "bench_util.hpp"
#include "comap/core/rng.hpp"
#include "comap/mapping/frontiers.hpp"
#include "comap/mapping/map_image.hpp"
#include "comap/core/map_codec.hpp"
#include "comap/mapping/mapper.hpp"
#include "comap/sim/fleet_sim.hpp"
#include "comap/sim/scene_generator.hpp"

using namespace comap;

int main(int argc, char** argv) {
  const std::string spec = argc > 1 ? argv[1] : "mp3d-middle:1";
  const int steps = argc > 2 ? std::stoi(argv[2]) : 300;
  const Scene scene = bench::scene_of(spec);
  const GridGeometry geometry = scene.map_geometry(480);

  // Frames of 3 robots wandering (forward, turning away after a bump).
  Config config;
  sim::FleetSim fleet(scene, config);
  std::vector<std::pair<RobotId, Pose2>> starts;
  for (int i = 0; i < 3; ++i) {
    const auto id = fleet.add_robot().value();
    starts.push_back({id, fleet.robot(id)->pose});
  }
  const auto& cam = fleet.camera();
  const mapping::Intrinsics k{cam.width, cam.height, cam.fx, cam.fy, cam.cx, cam.cy};
  std::vector<std::vector<mapping::DepthFrame>> frames;
  std::map<RobotId, std::vector<Point2>> trajectories;
  Rng rng(11);
  std::map<RobotId, int> turning;
  for (int t = 0; t < steps; ++t) {
    std::map<RobotId, Action> actions;
    for (const auto& id : fleet.robot_ids()) {
      if (fleet.robot(id)->bumped || rng.bernoulli(0.03)) turning[id] = static_cast<int>(rng.uniform_int(3, 14));
      actions[id] = turning[id]-- > 0 ? Action::kTurnLeft : Action::kMoveForward;
    }
    fleet.step(actions);
    std::vector<mapping::DepthFrame> step_frames;
    for (const auto& id : fleet.robot_ids()) trajectories[id].push_back(fleet.robot(id)->pose.translation());
    for (auto& o : fleet.observe()) step_frames.push_back({o.id, o.step, o.pose, o.camera.height_m, k, std::move(o.depth)});
    frames.push_back(std::move(step_frames));
  }

  // comap: the whole path (back-projection, PCL transform, free-space rays, fusion).
  std::size_t points = 0;
  auto run_comap = [&](bool count) {
    mapping::Mapper m(geometry, config.mapping, config.robot);
    for (const auto& [id, pose] : starts) (void)m.add_robot(id, pose);
    for (const auto& fs : frames)
      for (const auto& f : fs) {
        const auto r = m.integrate(f);
        if (count) points += r->points;
      }
    return m;
  };
  const mapping::Mapper final_mapper = run_comap(true);
  const double t_comap = bench::median_seconds(5, [&] { run_comap(false); });

  // OctoMap: the same points (within the 3.2 m range) as world clouds, made
  // beforehand so that only insertPointCloud is timed.
  std::vector<std::pair<octomap::Pointcloud, octomap::point3d>> clouds;
  std::size_t octo_points = 0;
  for (const auto& fs : frames)
    for (const auto& f : fs) {
      octomap::Pointcloud pc;
      const double c = std::cos(f.pose.theta), s = std::sin(f.pose.theta);
      for (int v = 0; v < k.height; ++v)
        for (int u = 0; u < k.width; ++u) {
          const float d = f.depth[static_cast<std::size_t>(v) * k.width + u];
          if (!(d > 0 && d <= config.mapping.range_m)) continue;
          const double xc = (u - k.cx) / k.fx, yc = (v - k.cy) / k.fy;
          pc.push_back(static_cast<float>(f.pose.x + d * (c + xc * s)), static_cast<float>(f.pose.y + d * (s - xc * c)),
                       static_cast<float>(f.camera_height_m - d * yc));
        }
      octo_points += pc.size();
      clouds.push_back({pc, octomap::point3d(f.pose.x, f.pose.y, f.camera_height_m)});
    }
  const double t_octo = bench::median_seconds(1, [&] {
    octomap::OcTree tree(geometry.resolution);
    for (const auto& [pc, origin] : clouds) tree.insertPointCloud(pc, origin);
  });

  std::printf("scene %s, 3 robots, %d steps: %zu frames, %zu points within %.1f m\n\n", scene.name.c_str(), steps,
              clouds.size(), points, config.mapping.range_m);
  std::printf("| mapper | points/s | ms per frame | vs anchor |\n|---|---|---|---|\n");
  const double comap_rate = points / t_comap, octo_rate = octo_points / t_octo;
  std::printf("| OctoMap insertPointCloud, 10 cm (anchor) | %.2f M | %.3f | 1.0x |\n", octo_rate / 1e6,
              t_octo * 1e3 / clouds.size());
  std::printf("| comap Mapper::integrate | %.2f M | %.3f | %.1fx |\n\n", comap_rate / 1e6, t_comap * 1e3 / clouds.size(),
              comap_rate / octo_rate);

  const auto& map = final_mapper.static_map();
  mapping::Frontiers fr;
  const double t_frontier = bench::median_seconds(51, [&] { fr = mapping::extract_frontiers(map, config.mapping); });
  const auto cov = mapping::coverage(final_mapper.map(), scene);
  std::printf("frontier extraction on the %dx%d map after the run (%.1f %% covered): %.3f ms, %zu clusters, %zu nodes\n\n",
              geometry.width, geometry.height, cov.percent, t_frontier * 1e3, fr.clusters.size(), fr.nodes.size());

  // Bytes per step on the wire.
  mapping::Mapper m(geometry, config.mapping, config.robot);
  for (const auto& [id, pose] : starts) (void)m.add_robot(id, pose);
  (void)m.take_changed_tiles();
  std::vector<std::size_t> bytes;
  std::size_t tiles = 0;
  for (const auto& fs : frames) {
    m.integrate_all(fs);
    const auto patch = encode_patch(m.map(), m.take_changed_tiles(), m.tile_size());
    bytes.push_back(patch.byte_size());
    tiles += patch.tiles.size();
  }
  std::vector<std::size_t> sorted = bytes;
  std::sort(sorted.begin(), sorted.end());
  double mean = 0;
  for (auto b : bytes) mean += b;
  mean /= bytes.size();
  const std::size_t raw_tile = 32 * 32 / 4;  // 2 bits a cell, uncompressed
  std::printf("| map updates, 3 robots | bytes |\n|---|---|\n");
  std::printf("| mean per step | %.0f |\n| median per step | %zu |\n| largest step | %zu |\n", mean,
              sorted[sorted.size() / 2], sorted.back());
  std::printf("| tiles per step (mean) | %.1f |\n", static_cast<double>(tiles) / bytes.size());
  std::printf("| the same tiles at 2 bits a cell, uncompressed (mean) | %.0f |\n",
              static_cast<double>(tiles) / bytes.size() * (raw_tile + 4));
  std::printf("| full snapshot at the end | %zu |\n", encode_snapshot(m.map()).bytes.size());

  if (argc > 3) {
    mapping::MapDrawing drawing;
    drawing.frontiers = &fr.cells;
    drawing.crop_to_explored = true;
    drawing.pixels_per_cell = 3;
    for (const auto& id : fleet.robot_ids()) drawing.robots.push_back({fleet.robot(id)->pose, trajectories[id], {}});
    mapping::write_map_png(m.map(), argv[3], drawing);
    std::printf("\nwrote %s\n", argv[3]);
  }
}
