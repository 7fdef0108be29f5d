// comap's fast marching against scikit-fmm (the anchor, run as the authors'
// planner runs it) on the same masked 480 x 480 grid from the same source.
//   bench_fmm [scene-preset:seed]
// Needs /usr/bin/python3 with scikit-fmm (Debian: python3-scikit-fmm).
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <string>

#include "bench_util.hpp"
#include "comap/planning/fmm.hpp"
#include "comap/sim/scene_generator.hpp"

using namespace comap;

int main(int argc, char** argv) {
  const std::string spec = argc > 1 ? argv[1] : "mp3d-large:3";
  const Scene scene = bench::scene_of(spec);
  // The scene's drivable cells, placed in the 480 x 480 map; the source in its middle.
  const GridGeometry g = scene.map_geometry(480);
  GridMap<std::uint8_t> passable(g, 0);
  const int ox = static_cast<int>(std::lround((scene.grid.origin.x - g.origin.x) / g.resolution));
  const int oy = static_cast<int>(std::lround((scene.grid.origin.y - g.origin.y) / g.resolution));
  std::size_t open = 0;
  for (int y = 0; y < scene.grid.height; ++y)
    for (int x = 0; x < scene.grid.width; ++x)
      if (scene.spawn_region(x, y)) passable(x + ox, y + oy) = 1, ++open;
  Cell source{-1, -1};
  double best = 1e9;
  for (int y = 0; y < g.height; ++y)
    for (int x = 0; x < g.width; ++x)
      if (passable(x, y) && std::hypot(x - 240.0, y - 240.0) < best) best = std::hypot(x - 240.0, y - 240.0), source = {x, y};

  planning::FastMarching fm;
  GridMap<float> ours;
  fm.solve(passable, {source}, ours);
  const double t_ours = bench::median_seconds(101, [&] { fm.solve(passable, {source}, ours); });

  const std::string in = "/tmp/comap_bench_fmm_grid.bin", out = "/tmp/comap_bench_fmm_dist.bin";
  {
    std::ofstream f(in, std::ios::binary);
    const std::int32_t head[4] = {g.width, g.height, source.x, source.y};
    f.write(reinterpret_cast<const char*>(head), sizeof head);
    f.write(reinterpret_cast<const char*>(passable.data().data()), static_cast<std::streamsize>(passable.data().size()));
  }
  const std::string script = std::string(COMAP_BENCH_DIR) + "/skfmm_reference.py";
  const std::string cmd = "/usr/bin/python3 " + script + " " + in + " " + out + " 21";
  FILE* p = popen(cmd.c_str(), "r");
  double t_sk_ms = -1;
  if (!p || std::fscanf(p, "%lf", &t_sk_ms) != 1 || pclose(p) != 0) {
    std::fprintf(stderr, "bench_fmm: '%s' failed (is python3-scikit-fmm installed?)\n", cmd.c_str());
    return 1;
  }
  std::vector<float> sk(g.cell_count());
  std::ifstream(out, std::ios::binary).read(reinterpret_cast<char*>(sk.data()), static_cast<std::streamsize>(sk.size() * 4));

  // Relative differences from 1 m and from 2 m out (next to a point source
  // every first-order scheme is least accurate).
  struct Diff {
    double from_cells, worst_rel = 0, worst_abs = 0, sum_rel = 0;
    std::size_t compared = 0;
  };
  Diff diffs[2] = {{10.0}, {20.0}};
  std::size_t reach_mismatch = 0;
  for (std::size_t i = 0; i < sk.size(); ++i) {
    const double a = ours.data()[i] / g.resolution, b = sk[i];  // cells
    if (std::isfinite(a) != std::isfinite(b)) {
      ++reach_mismatch;
      continue;
    }
    for (Diff& d : diffs) {
      if (!std::isfinite(a) || b < d.from_cells) continue;
      ++d.compared;
      d.worst_abs = std::max(d.worst_abs, std::abs(a - b));
      d.worst_rel = std::max(d.worst_rel, std::abs(a - b) / b);
      d.sum_rel += std::abs(a - b) / b;
    }
  }
  // Where the straight segment from the source stays in passable cells, the
  // geodesic distance is the Euclidean one: there both solvers can be held
  // against the exact answer.
  struct Exact {
    double worst_rel = 0, sum_rel = 0;
    std::size_t compared = 0;
  };
  Exact exact_ours, exact_sk;
  for (int y = 0; y < g.height; ++y)
    for (int x = 0; x < g.width; ++x) {
      const std::size_t i = g.index({x, y});
      const double e = std::hypot(x - source.x, y - source.y);
      if (!passable(x, y) || e < 10 || !std::isfinite(sk[i])) continue;
      bool visible = true;
      const int n = static_cast<int>(std::ceil(e * 4));
      for (int k = 1; k < n && visible; ++k) {
        const double t = static_cast<double>(k) / n;
        visible = passable(static_cast<int>(std::floor(source.x + 0.5 + t * (x - source.x))),
                           static_cast<int>(std::floor(source.y + 0.5 + t * (y - source.y))));
      }
      if (!visible) continue;
      for (auto [d, v] : {std::pair<Exact*, double>{&exact_ours, ours.data()[i] / g.resolution}, {&exact_sk, sk[i]}}) {
        ++d->compared;
        d->worst_rel = std::max(d->worst_rel, std::abs(v - e) / e);
        d->sum_rel += std::abs(v - e) / e;
      }
    }

  std::printf("scene %s in a 480 x 480 map: %zu passable cells, source (%d, %d)\n\n", scene.name.c_str(), open, source.x,
              source.y);
  std::printf("| solver | ms | vs anchor |\n|---|---|---|\n");
  std::printf("| scikit-fmm distance, order 2 (anchor) | %.2f | 1.0x |\n", t_sk_ms);
  std::printf("| comap FastMarching | %.2f | %.1fx |\n\n", t_ours * 1e3, t_sk_ms / (t_ours * 1e3));
  std::printf("| difference to scikit-fmm | cells compared | largest | largest (cells) | mean |\n|---|---|---|---|---|\n");
  for (const Diff& d : diffs)
    std::printf("| from %.0f m out | %zu | %.2f %% | %.2f | %.2f %% |\n", d.from_cells * g.resolution, d.compared,
                100 * d.worst_rel, d.worst_abs, 100 * d.sum_rel / std::max<std::size_t>(d.compared, 1));
  std::printf("\nreachability differs on %zu cells\n\n", reach_mismatch);
  std::printf("| against the exact distance (%zu cells in line of sight, from 1 m out) | largest | mean |\n|---|---|---|\n",
              exact_ours.compared);
  for (auto [name, d] : {std::pair<const char*, Exact*>{"scikit-fmm", &exact_sk}, {"comap FastMarching", &exact_ours}})
    std::printf("| %s | %.2f %% | %.2f %% |\n", name, 100 * d->worst_rel, 100 * d->sum_rel / std::max<std::size_t>(d->compared, 1));
}
