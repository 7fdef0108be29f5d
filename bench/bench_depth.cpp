// Depth rendering throughput: comap's Embree backend against plain
// btCollisionWorld::rayTest (the anchor) on the same scene, views and rays.
//   bench_depth [scene-preset:seed] [views]
#include <cmath>
#include <cstdio>
#include <string>

#include "bench_util.hpp"
#include "comap/core/rng.hpp"
#include "comap/sim/camera.hpp"
#include "comap/sim/scene_generator.hpp"

using namespace comap;
using namespace comap::sim;

int main(int argc, char** argv) {
  const std::string spec = argc > 1 ? argv[1] : "mp3d-middle:1";
  const int n_views = argc > 2 ? std::stoi(argv[2]) : 32;
  const Scene scene = bench::scene_of(spec);
  const CameraModel cam = CameraModel::from_config({});

  // Views at random spawnable cells, each robot visible to the others.
  Rng rng(42);
  std::vector<View> views;
  std::vector<Cylinder> robots;
  const auto& g = scene.grid;
  while (static_cast<int>(views.size()) < n_views) {
    const std::size_t i = rng.uniform_int(0, static_cast<std::int64_t>(g.cell_count()) - 1);
    if (!scene.spawn_region.data()[i]) continue;
    const Point2 c = g.cell_center(g.cell_of_index(i));
    views.push_back({{Pose2(c.x, c.y, rng.uniform(-3.14159, 3.14159)), 0.5}, static_cast<int>(robots.size())});
    robots.push_back({c, 0.18, 0.5});
  }
  const double rays = static_cast<double>(views.size()) * cam.width * cam.height;
  std::printf("scene %s: %zu boxes, %.0f m² explorable; %d views of %dx%d = %.0f rays per render\n\n", scene.name.c_str(),
              scene.boxes.size(), scene.explorable_area_m2, n_views, cam.width, cam.height, rays);

  struct Row {
    std::string backend;
    int threads;
    double rays_per_s;
  };
  // Once with every robot in the world (each camera sees the other 31), once
  // with the static scene only.
  for (const bool with_robots : {true, false}) {
    const std::vector<Cylinder> bodies = with_robots ? robots : std::vector<Cylinder>{};
    std::vector<View> vs = views;
    if (!with_robots)
      for (auto& v : vs) v.self = -1;
    std::vector<Row> rows;
    std::vector<DepthImage> reference, out;
    {
      auto bullet = make_renderer("bullet", scene);
      const double t = bench::median_seconds(3, [&] { bullet->render(cam, vs, bodies, reference); });
      rows.push_back({"bullet rayTest (anchor)", 1, rays / t});
    }
    for (int threads : {1, 2}) {
      auto embree = make_renderer("embree", scene, RendererOptions{threads});
      embree->render(cam, vs, bodies, out);  // warm up
      const double t = bench::median_seconds(9, [&] { embree->render(cam, vs, bodies, out); });
      rows.push_back({"embree + analytic robots", threads, rays / t});
    }

    std::size_t compared = 0, off = 0, only_embree = 0, only_bullet = 0;
    double worst = 0;
    for (std::size_t v = 0; v < out.size(); ++v)
      for (std::size_t p = 0; p < out[v].size(); ++p) {
        ++compared;
        const double d = std::abs(out[v][p] - reference[v][p]);
        worst = std::max(worst, d);
        off += d > 0.01;
        only_embree += d > 0.01 && reference[v][p] == 0.0f;
        only_bullet += d > 0.01 && out[v][p] == 0.0f;
      }

    std::printf("%s\n\n| backend | threads | rays/s | vs anchor |\n|---|---|---|---|\n",
                with_robots ? "with the 32 robots in view of each other:" : "static scene only:");
    for (const Row& r : rows)
      std::printf("| %s | %d | %s M | %sx |\n", r.backend.c_str(), r.threads,
                  bench::fmt("%.2f", r.rays_per_s / 1e6).c_str(),
                  bench::fmt("%.1f", r.rays_per_s / rows[0].rays_per_s).c_str());
    std::printf("\nagreement: %zu of %zu pixels (%.3f %%) differ by more than 1 cm, largest %.3f m; "
                "%zu with a hit only in embree, %zu only in bullet\n\n",
                off, compared, 100.0 * off / compared, worst, only_embree, only_bullet);
  }
}
