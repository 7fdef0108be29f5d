#pragma once
// An office floor plan as a ROS map_server file (a PGM and its YAML), drawn
// here so that tests and benchmarks of large maps need no download: an outer
// wall, a grid of 2 m corridors (three each way), and between them blocks of
// rooms along the corridors, each with a 1 m door; the middle of every block
// is a solid core, as stairs and shafts are. Deterministic: the same options
// give the same bytes.

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

namespace comap::sim::testing {

struct OfficePlan {
  double width_m{54.0};   ///< outer size of the building, walls included
  double height_m{59.0};
  double resolution_m{0.1};
  double wall_m{0.2};
  double corridor_m{2.0};
  double room_depth_m{5.0};
  double room_width_m{8.0};  ///< at most; a block's side is split into equal rooms
};

/// Writes `dir`/`stem`.pgm and `dir`/`stem`.yaml and returns the YAML's path.
/// The building's lower-left corner is at the world origin; 1 m of unknown
/// space surrounds it in the image.
inline std::string write_office_plan(const std::filesystem::path& dir, const OfficePlan& p = {},
                                     const std::string& stem = "office") {
  constexpr unsigned char kFree = 254, kWall = 0, kUnknown = 205;
  const double r = p.resolution_m;
  const int border = static_cast<int>(std::lround(1.0 / r));
  const int bw = static_cast<int>(std::lround(p.width_m / r)), bh = static_cast<int>(std::lround(p.height_m / r));
  const int iw = bw + 2 * border, ih = bh + 2 * border;
  std::vector<unsigned char> px(static_cast<std::size_t>(iw) * ih, kUnknown);
  // Fills the building-frame rectangle [x0, x1) x [y0, y1) in metres (y up).
  auto fill = [&](double x0, double y0, double x1, double y1, unsigned char v) {
    const int c0 = border + static_cast<int>(std::lround(x0 / r)), c1 = border + static_cast<int>(std::lround(x1 / r));
    const int b0 = border + static_cast<int>(std::lround(y0 / r)), b1 = border + static_cast<int>(std::lround(y1 / r));
    for (int b = std::max(b0, 0); b < std::min(b1, ih); ++b)
      for (int c = std::max(c0, 0); c < std::min(c1, iw); ++c) px[static_cast<std::size_t>(ih - 1 - b) * iw + c] = v;
  };
  const double t = p.wall_m, w = p.width_m, h = p.height_m, cw = p.corridor_m;
  fill(0, 0, w, h, kWall);
  const double xs[3] = {t, 0.5 * (w - cw), w - t - cw}, ys[3] = {t, 0.5 * (h - cw), h - t - cw};
  for (double x : xs) fill(x, t, x + cw, h - t, kFree);
  for (double y : ys) fill(t, y, w - t, y + cw, kFree);
  // The four blocks between the corridors: a row of rooms along the corridor
  // below and one along the corridor above, doors onto them.
  for (int i = 0; i < 2; ++i)
    for (int j = 0; j < 2; ++j) {
      const double x0 = xs[i] + cw + t, x1 = xs[i + 1] - t, y0 = ys[j] + cw + t, y1 = ys[j + 1] - t;
      const int rooms = std::max(1, static_cast<int>(std::ceil((x1 - x0 + t) / (p.room_width_m + t))));
      const double room_w = (x1 - x0 - (rooms - 1) * t) / rooms;
      for (int k = 0; k < rooms; ++k) {
        const double rx = x0 + k * (room_w + t), mid = rx + 0.5 * room_w;
        fill(rx, y0, rx + room_w, y0 + p.room_depth_m, kFree);  // along the corridor below
        fill(mid - 0.5, y0 - t, mid + 0.5, y0, kFree);
        fill(rx, y1 - p.room_depth_m, rx + room_w, y1, kFree);  // along the corridor above
        fill(mid - 0.5, y1, mid + 0.5, y1 + t, kFree);
      }
    }
  std::filesystem::create_directories(dir);
  {
    std::ofstream pgm(dir / (stem + ".pgm"), std::ios::binary);
    pgm << "P5\n" << iw << " " << ih << "\n255\n";
    pgm.write(reinterpret_cast<const char*>(px.data()), static_cast<std::streamsize>(px.size()));
  }
  const std::string yaml = (dir / (stem + ".yaml")).string();
  std::ofstream(yaml) << "image: " << stem << ".pgm\nresolution: " << r << "\norigin: [" << -border * r << ", "
                      << -border * r << ", 0]\nnegate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.196\n";
  return yaml;
}

}  // namespace comap::sim::testing
