// Mapping throughput on the same frames: comap against the authors' map
// builder re-run in numpy (the anchor, bench/mapbuilder_reference.py), with
// OctoMap as a reference that does different work; how far comap's map and
// the anchor's agree; frontier extraction time on a full 480 x 480 map; and
// bytes per step of map updates.
//   bench_mapping [scene-preset:seed] [steps] [map.png]
// Needs /usr/bin/python3 with numpy (Debian: python3-numpy).
#include <octomap/octomap.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <stdexcept>
#include <string>

#include "bench_util.hpp"
#include "comap/core/rng.hpp"
#include "comap/mapping/frontiers.hpp"
#include "comap/referee/coverage.hpp"
#include "comap/mapping/map_image.hpp"
#include "comap/core/map_codec.hpp"
#include "comap/mapping/mapper.hpp"
#include "comap/sim/fleet_sim.hpp"
#include "comap/sim/scene_generator.hpp"

using namespace comap;

namespace {

// Every mapper is timed alike: the median CPU time of this many runs over all frames.
constexpr int kRepeats = 5;

template <class T>
void write_raw(const std::filesystem::path& path, const std::vector<T>& values) {
  std::ofstream f(path, std::ios::binary);
  f.write(reinterpret_cast<const char*>(values.data()), static_cast<std::streamsize>(values.size() * sizeof(T)));
  if (!f) throw std::runtime_error("bench_mapping: cannot write " + path.string());
}

std::vector<std::uint8_t> read_raw(const std::filesystem::path& path, std::size_t count) {
  std::vector<std::uint8_t> v(count);
  std::ifstream f(path, std::ios::binary);
  f.read(reinterpret_cast<char*>(v.data()), static_cast<std::streamsize>(count));
  if (!f)
    throw std::runtime_error("bench_mapping: " + path.string() + " holds fewer than " + std::to_string(count) +
                             " cells");
  return v;
}

// The authors' builder in numpy, run by bench/mapbuilder_reference.py on the
// same frames: its median time and point count, and its occupied and
// explored cells.
struct NumpyAnchor {
  double seconds{0};
  std::size_t points{0};
  std::vector<std::uint8_t> occupied, explored;
  std::vector<std::uint8_t> occupied_comap_rules;  ///< untimed, under comap's rules: a cross-check
};

NumpyAnchor run_numpy_anchor(const std::vector<std::vector<mapping::DepthFrame>>& frames,
                             const std::vector<std::pair<RobotId, Pose2>>& starts, const mapping::Intrinsics& k,
                             const GridGeometry& g, const Config& config) {
  char pattern[] = "/tmp/comap_bench_mapping_XXXXXX";
  if (!mkdtemp(pattern)) throw std::runtime_error("bench_mapping: cannot make a folder in /tmp");
  const std::filesystem::path dir = pattern;
  struct RemoveOnExit {  // the folder goes whichever way this returns
    std::filesystem::path dir;
    ~RemoveOnExit() { std::filesystem::remove_all(dir); }
  } remove_on_exit{dir};
  std::vector<float> depth;
  std::vector<double> poses, start_xy;
  std::vector<std::int32_t> robot_index;
  std::map<RobotId, std::int32_t> index_of;
  for (const auto& [id, pose] : starts) {
    index_of[id] = static_cast<std::int32_t>(index_of.size());
    start_xy.insert(start_xy.end(), {pose.x, pose.y});
  }
  std::size_t count = 0;
  for (const auto& fs : frames)
    for (const auto& f : fs) {
      depth.insert(depth.end(), f.depth.begin(), f.depth.end());
      poses.insert(poses.end(), {f.pose.x, f.pose.y, f.pose.theta, f.camera_height_m});
      robot_index.push_back(index_of.at(f.robot));
      ++count;
    }
  write_raw(dir / "depth.f32", depth);
  write_raw(dir / "poses.f64", poses);
  write_raw(dir / "robots.i32", robot_index);
  write_raw(dir / "starts.f64", start_xy);
  const double band_lo = config.mapping.floor_offset_m, band_hi = config.robot.height_m + config.mapping.head_offset_m;
  {
    std::ofstream meta(dir / "meta.txt");
    meta.precision(17);
    meta << "frames " << count << "\nwidth " << k.width << "\nheight " << k.height << "\nfx " << k.fx << "\nfy " << k.fy
         << "\ncx " << k.cx << "\ncy " << k.cy << "\nrange_m " << config.mapping.range_m << "\nband_lo " << band_lo
         << "\nband_hi " << band_hi << "\ngrid_width " << g.width << "\ngrid_height " << g.height << "\nresolution "
         << g.resolution << "\norigin_x " << g.origin.x << "\norigin_y " << g.origin.y << "\nrobot_radius_m "
         << config.robot.radius_m << "\nrobot_height_m "
         << config.robot.height_m
         // mapper.cpp's kSurfaceStep and kBodyMargin, for the cross-check under comap's rules
         << "\nsurface_step_m 0.02\nbody_margin_m 0.06\n";
  }
  const std::string cmd = "/usr/bin/python3 " + std::string(COMAP_BENCH_DIR) + "/mapbuilder_reference.py " +
                          dir.string() + " " + std::to_string(kRepeats);
  FILE* p = popen(cmd.c_str(), "r");
  double ms = -1;
  unsigned long long points = 0;
  const bool ok = p && std::fscanf(p, "%lf %llu", &ms, &points) == 2;
  if (!p || pclose(p) != 0 || !ok)
    throw std::runtime_error("bench_mapping: '" + cmd + "' failed (is python3-numpy installed?)");
  return {ms / 1e3, points, read_raw(dir / "occupied.u8", g.cell_count()),
          read_raw(dir / "explored.u8", g.cell_count()), read_raw(dir / "occupied_comap_rules.u8", g.cell_count())};
}

}  // namespace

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
  const double t_comap = bench::median_cpu_seconds(kRepeats, [&] { run_comap(false); });

  // The anchor: the authors' numpy builder on the same frames, band and grid.
  NumpyAnchor numpy;
  try {
    numpy = run_numpy_anchor(frames, starts, k, geometry, config);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "%s\n", e.what());
    return 1;
  }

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
  const double t_octo = bench::median_cpu_seconds(kRepeats, [&] {
    octomap::OcTree tree(geometry.resolution);
    for (const auto& [pc, origin] : clouds) tree.insertPointCloud(pc, origin);
  });

  std::printf(
      "scene %s, 3 robots, %d steps: %zu frames, %zu points within %.1f m (numpy: %zu, OctoMap: %zu); "
      "median CPU times of %d runs over every frame\n\n",
      scene.name.c_str(), steps, clouds.size(), points, config.mapping.range_m, numpy.points, octo_points, kRepeats);
  const double n_frames = static_cast<double>(clouds.size());
  const double comap_rate = points / t_comap, numpy_rate = numpy.points / numpy.seconds,
               octo_rate = octo_points / t_octo;
  std::printf("| mapper | work per frame | points per CPU s | CPU ms per frame | vs anchor |\n|---|---|---|---|---|\n");
  std::printf(
      "| numpy map builder, the authors' way (anchor) | project, bin by cell and height band (np.digitize, "
      "np.bincount), add counts, threshold; no free-space rays | %.2f M | %.3f | 1.0x |\n",
      numpy_rate / 1e6, numpy.seconds * 1e3 / n_frames);
  std::printf(
      "| comap Mapper::integrate | the same binning, plus one free-space ray per image column, other robots' "
      "bodies masked | %.2f M | %.3f | %.1fx |\n",
      comap_rate / 1e6, t_comap * 1e3 / n_frames, comap_rate / numpy_rate);
  std::printf(
      "| OctoMap insertPointCloud, 10 cm (reference, different work) | a 3-D ray per point into an octree, "
      "log-odds on every cell it crosses | %.2f M | %.3f | not comparable |\n\n",
      octo_rate / 1e6, t_octo * 1e3 / n_frames);

  // Cell by cell on the same grid: comap's static map (robots' bodies not in
  // it) against the anchor's. Occupied cells come from points alone in both;
  // comap's explored cells also come from its free-space rays, so for
  // explored only the anchor's cells are looked up in comap's map.
  const auto& sm = final_mapper.static_map();
  const auto& g = sm.geometry();
  std::size_t occ_comap = 0, occ_numpy = 0, occ_both = 0, near_comap = 0, near_numpy = 0, exp_comap = 0, exp_numpy = 0,
              exp_both = 0, occ_rules = 0, rules_both = 0;
  auto occupied_near = [&](auto&& occupied, int x, int y) {
    for (int dy = -1; dy <= 1; ++dy)
      for (int dx = -1; dx <= 1; ++dx)
        if (g.contains({x + dx, y + dy}) && occupied(x + dx, y + dy)) return true;
    return false;
  };
  auto numpy_occupied = [&](int x, int y) { return numpy.occupied[g.index({x, y})] != 0; };
  auto comap_occupied = [&](int x, int y) { return sm.occupied()(x, y) != 0; };
  for (int y = 0; y < g.height; ++y)
    for (int x = 0; x < g.width; ++x) {
      const bool a = comap_occupied(x, y), b = numpy_occupied(x, y);
      occ_comap += a, occ_numpy += b, occ_both += a && b;
      const bool st = numpy.occupied_comap_rules[g.index({x, y})] != 0;
      occ_rules += st, rules_both += a && st;
      near_comap += a && occupied_near(numpy_occupied, x, y);
      near_numpy += b && occupied_near(comap_occupied, x, y);
      const bool ea = sm.explored()(x, y) != 0, eb = numpy.explored[g.index({x, y})] != 0;
      exp_comap += ea, exp_numpy += eb, exp_both += ea && eb;
    }
  auto pct = [](std::size_t a, std::size_t b) {
    return b ? 100.0 * static_cast<double>(a) / static_cast<double>(b) : 0.0;
  };
  std::printf(
      "comap's map against the anchor's on the same frames and grid (comap steps obstacle points 2 cm into "
      "their surface, leaves out points on other robots and never clears an occupied cell; the anchor, as the "
      "authors' builder, does none of that but clears a cell's counts when a frame sees only floor in it):\n\n");
  std::printf("| cells | comap | anchor | in both | agreement |\n|---|---|---|---|---|\n");
  std::printf("| occupied | %zu | %zu | %zu | %.1f %% of the cells either marks |\n", occ_comap, occ_numpy, occ_both,
              pct(occ_both, occ_comap + occ_numpy - occ_both));
  std::printf(
      "| occupied, with one of the other's within one cell | %zu | %zu | | %.1f %% of comap's, %.1f %% of the "
      "anchor's |\n",
      near_comap, near_numpy, pct(near_comap, occ_comap), pct(near_numpy, occ_numpy));
  std::printf(
      "| occupied, the anchor under comap's three rules (untimed cross-check) | %zu | %zu | %zu | %.1f %% of the "
      "cells either marks |\n",
      occ_comap, occ_rules, rules_both, pct(rules_both, occ_comap + occ_rules - rules_both));
  std::printf(
      "| explored (comap: points and free-space rays; anchor: points only) | %zu | %zu | %zu | %.1f %% of the "
      "anchor's are explored in comap |\n\n",
      exp_comap, exp_numpy, exp_both, pct(exp_both, exp_numpy));

  const auto& map = sm;
  mapping::Frontiers fr;
  const double t_frontier =
      bench::median_cpu_seconds(51, [&] { fr = mapping::extract_frontiers(map, config.mapping); });
  const auto cov = referee::coverage(final_mapper.map(), scene);
  std::printf(
      "frontier extraction on the %dx%d map after the run (%.1f %% covered): %.3f CPU ms, %zu clusters, %zu nodes\n\n",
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
