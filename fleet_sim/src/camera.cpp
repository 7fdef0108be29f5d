#include "comap/sim/camera.hpp"

#include <algorithm>
#include <cmath>

#include "comap/core/result.hpp"

namespace comap::sim {

std::unique_ptr<DepthRenderer> make_embree_renderer(const Scene& scene, const RendererOptions& options);
std::unique_ptr<DepthRenderer> make_bullet_renderer(const Scene& scene);

CameraModel CameraModel::from_config(const CameraConfig& c) {
  CameraModel m;
  m.width = c.width;
  m.height = c.height;
  m.fx = m.fy = 0.5 * c.width / std::tan(0.5 * deg_to_rad(c.hfov_deg));
  m.cx = 0.5 * (c.width - 1);
  m.cy = 0.5 * (c.height - 1);
  m.max_range_m = c.max_range_m;
  return m;
}

double CameraModel::row_reach(int v, double camera_height_m) const {
  const double yc = (v - cy) / fy;  // image y points down: an upward ray has yc < 0
  if (yc >= 0 || !std::isfinite(ceiling_m)) return max_range_m;
  return std::clamp((ceiling_m - camera_height_m) / -yc, 0.0, max_range_m);
}

std::unique_ptr<DepthRenderer> make_renderer(const std::string& name, const Scene& scene,
                                             const RendererOptions& options) {
  if (name == "embree") return make_embree_renderer(scene, options);
  if (name == "bullet") return make_bullet_renderer(scene);
  throw Exception(ErrorCode::kNotFound, "unknown depth renderer '" + name + "' (valid: embree, bullet)");
}

TriangleMesh scene_mesh(const Scene& scene) {
  TriangleMesh mesh;
  auto vertex = [&](double x, double y, double z) {
    mesh.vertices.insert(mesh.vertices.end(), {static_cast<float>(x), static_cast<float>(y), static_cast<float>(z)});
    return static_cast<std::uint32_t>(mesh.vertices.size() / 3 - 1);
  };
  auto quad = [&](std::uint32_t a, std::uint32_t b, std::uint32_t c, std::uint32_t d) {
    mesh.indices.insert(mesh.indices.end(), {a, b, c, a, c, d});
  };
  for (const Box& b : scene.boxes) {
    std::uint32_t v[8];
    for (int k = 0; k < 8; ++k)
      v[k] = vertex((k & 1) ? b.max_x : b.min_x, (k & 2) ? b.max_y : b.min_y, (k & 4) ? b.max_z : b.min_z);
    quad(v[0], v[2], v[3], v[1]);  // bottom (seen from under a table top)
    quad(v[4], v[5], v[7], v[6]);  // top
    quad(v[0], v[1], v[5], v[4]);  // -y
    quad(v[2], v[6], v[7], v[3]);  // +y
    quad(v[0], v[4], v[6], v[2]);  // -x
    quad(v[1], v[3], v[7], v[5]);  // +x
  }
  // The floor reaches well past the scene, so that a camera anywhere in it
  // sees floor out to its range.
  const auto& g = scene.grid;
  constexpr double kFloorMargin = 50.0;
  const double x0 = g.origin.x - kFloorMargin, y0 = g.origin.y - kFloorMargin;
  const double x1 = g.origin.x + g.width_m() + kFloorMargin, y1 = g.origin.y + g.height_m() + kFloorMargin;
  quad(vertex(x0, y0, 0), vertex(x1, y0, 0), vertex(x1, y1, 0), vertex(x0, y1, 0));
  return mesh;
}

}  // namespace comap::sim
