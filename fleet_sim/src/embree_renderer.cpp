// Depth by Embree: the static scene in one BVH, the robots as analytic
// cylinders (they move every step; rebuilding a BVH for them would cost more
// than testing the few that are in range), rows of all views spread over TBB.
#include <embree3/rtcore.h>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <cmath>
#include <limits>

#include "comap/core/result.hpp"
#include "comap/sim/camera.hpp"

namespace comap::sim {
namespace {

/// The nearer of `best` and the t > 0 where o + t d enters the cylinder (side or top).
inline float hit_cylinder(const float o[3], const float d[3], const Cylinder& c, float best) {
  const float ox = o[0] - static_cast<float>(c.center.x), oy = o[1] - static_cast<float>(c.center.y);
  const float r = static_cast<float>(c.radius_m), h = static_cast<float>(c.height_m);
  const float a = d[0] * d[0] + d[1] * d[1];
  if (a > 1e-12f) {
    const float b = ox * d[0] + oy * d[1];
    const float cc = ox * ox + oy * oy - r * r;
    const float disc = b * b - a * cc;
    if (disc >= 0.0f) {
      const float t = (-b - std::sqrt(disc)) / a;  // entering the side
      if (t > 0.0f && t < best) {
        const float z = o[2] + t * d[2];
        if (z >= 0.0f && z <= h) best = t;
      }
    }
  }
  if (d[2] < 0.0f && o[2] > h) {  // the top cap, seen from above
    const float t = (h - o[2]) / d[2];
    const float x = ox + t * d[0], y = oy + t * d[1];
    if (t > 0.0f && t < best && x * x + y * y <= r * r) best = t;
  }
  return best;
}

class EmbreeRenderer final : public DepthRenderer {
 public:
  EmbreeRenderer(const Scene& scene, const RendererOptions& options)
      : arena_(options.threads > 0 ? options.threads : tbb::task_arena::automatic) {
    device_ = rtcNewDevice(nullptr);
    if (!device_) throw Exception(ErrorCode::kInternal, "Embree: cannot create a device");
    scene_ = rtcNewScene(device_);
    const TriangleMesh mesh = scene_mesh(scene);
    RTCGeometry geom = rtcNewGeometry(device_, RTC_GEOMETRY_TYPE_TRIANGLE);
    auto* vb = static_cast<float*>(rtcSetNewGeometryBuffer(geom, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3,
                                                           3 * sizeof(float), mesh.vertices.size() / 3));
    auto* ib = static_cast<unsigned*>(rtcSetNewGeometryBuffer(geom, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3,
                                                              3 * sizeof(unsigned), mesh.indices.size() / 3));
    std::copy(mesh.vertices.begin(), mesh.vertices.end(), vb);
    std::copy(mesh.indices.begin(), mesh.indices.end(), ib);
    rtcCommitGeometry(geom);
    rtcAttachGeometry(scene_, geom);
    rtcReleaseGeometry(geom);
    rtcSetSceneBuildQuality(scene_, RTC_BUILD_QUALITY_HIGH);
    rtcCommitScene(scene_);
  }
  ~EmbreeRenderer() override {
    rtcReleaseScene(scene_);
    rtcReleaseDevice(device_);
  }

  std::string name() const override { return "embree"; }

  void render(const CameraModel& cam, const std::vector<View>& views, const std::vector<Cylinder>& robots,
              std::vector<DepthImage>& out) override {
    out.resize(views.size());
    for (auto& img : out) img.assign(static_cast<std::size_t>(cam.width) * cam.height, 0.0f);
    // Per view, the cylinders that could appear in it.
    std::vector<std::vector<Cylinder>> nearby(views.size());
    const double reach =
        cam.max_range_m * std::sqrt(1.0 + std::pow(cam.cx / cam.fx, 2) + std::pow(cam.cy / cam.fy, 2));
    for (std::size_t i = 0; i < views.size(); ++i)
      for (std::size_t k = 0; k < robots.size(); ++k) {
        if (static_cast<int>(k) == views[i].self) continue;
        const Point2 rel = robots[k].center - views[i].camera.pose.translation();
        if (rel.norm() <= reach + robots[k].radius_m)
          nearby[i].push_back(robots[k]);
      }
    const std::size_t rows = views.size() * static_cast<std::size_t>(cam.height);
    arena_.execute([&] {
      tbb::parallel_for(tbb::blocked_range<std::size_t>(0, rows, 8), [&](const tbb::blocked_range<std::size_t>& r) {
        for (std::size_t row = r.begin(); row != r.end(); ++row) {
          const std::size_t vi = row / cam.height;
          render_row(cam, views[vi], nearby[vi], static_cast<int>(row % cam.height), out[vi]);
        }
      });
    });
  }

 private:
  void render_row(const CameraModel& cam, const View& view, const std::vector<Cylinder>& cyl, int v,
                  DepthImage& img) const {
    const double th = view.camera.pose.theta;
    const float c = static_cast<float>(std::cos(th)), s = static_cast<float>(std::sin(th));
    const float o[3] = {static_cast<float>(view.camera.pose.x), static_cast<float>(view.camera.pose.y),
                        static_cast<float>(view.camera.height_m)};
    const float yc = static_cast<float>((v - cam.cy) / cam.fy);
    const float t_max = static_cast<float>(cam.max_range_m);
    RTCIntersectContext ctx;
    rtcInitIntersectContext(&ctx);
    for (int u = 0; u < cam.width; ++u) {
      const float xc = static_cast<float>((u - cam.cx) / cam.fx);
      // Unnormalised so that its forward component is 1: then t is the depth.
      const float d[3] = {c + xc * s, s - xc * c, -yc};
      RTCRayHit rh;
      rh.ray.org_x = o[0], rh.ray.org_y = o[1], rh.ray.org_z = o[2];
      rh.ray.dir_x = d[0], rh.ray.dir_y = d[1], rh.ray.dir_z = d[2];
      rh.ray.tnear = 0.0f;
      rh.ray.tfar = t_max;
      rh.ray.mask = 0xFFFFFFFF;
      rh.ray.flags = 0;
      rh.ray.time = 0.0f;
      rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
      rtcIntersect1(scene_, &ctx, &rh);
      float t = rh.hit.geomID != RTC_INVALID_GEOMETRY_ID ? rh.ray.tfar : std::numeric_limits<float>::infinity();
      for (const Cylinder& cy : cyl) t = hit_cylinder(o, d, cy, t);
      img[static_cast<std::size_t>(v) * cam.width + u] = t <= t_max ? t : 0.0f;
    }
  }

  RTCDevice device_{nullptr};
  RTCScene scene_{nullptr};
  tbb::task_arena arena_;
};

}  // namespace

std::unique_ptr<DepthRenderer> make_embree_renderer(const Scene& scene, const RendererOptions& options) {
  return std::make_unique<EmbreeRenderer>(scene, options);
}

}  // namespace comap::sim
