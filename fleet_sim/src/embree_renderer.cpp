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
#include <numbers>
#include <optional>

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

/// A robot body and the image columns [u0, u1] it may cover.
struct Span {
  int u0, u1;
  Cylinder body;
};

/// The columns a cylinder can cover in a camera at `pose`, or nothing when it
/// is out of range or behind the camera.
std::optional<Span> columns_of(const CameraModel& cam, const Pose2& pose, const Cylinder& body, double reach) {
  const Point2 rel = body.center - pose.translation();
  const double dist = rel.norm();
  if (dist > reach + body.radius_m) return std::nullopt;
  if (dist <= 1.05 * body.radius_m) return Span{0, cam.width - 1, body};  // touching the camera
  const double forward = rel.x * std::cos(pose.theta) + rel.y * std::sin(pose.theta);
  const double right = rel.x * std::sin(pose.theta) - rel.y * std::cos(pose.theta);
  const double bearing = std::atan2(right, forward), half = std::asin(body.radius_m / dist);
  constexpr double kEdge = std::numbers::pi / 2 - 1e-3;
  const double a0 = std::max(bearing - half, -kEdge), a1 = std::min(bearing + half, kEdge);
  if (a0 > a1) return std::nullopt;  // behind the camera
  const int u0 = static_cast<int>(std::floor(cam.cx + cam.fx * std::tan(a0))) - 1;
  const int u1 = static_cast<int>(std::ceil(cam.cx + cam.fx * std::tan(a1))) + 1;
  if (u1 < 0 || u0 > cam.width - 1) return std::nullopt;
  return Span{std::max(u0, 0), std::min(u1, cam.width - 1), body};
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
    // Per view, the cylinders in range and the image columns each can cover:
    // with many robots, testing every cylinder on every ray would cost more
    // than the BVH traversal itself.
    std::vector<std::vector<Span>> nearby(views.size());
    const double reach =
        cam.max_range_m * std::sqrt(1.0 + std::pow(cam.cx / cam.fx, 2) + std::pow(cam.cy / cam.fy, 2));
    for (std::size_t i = 0; i < views.size(); ++i)
      for (std::size_t k = 0; k < robots.size(); ++k) {
        if (static_cast<int>(k) == views[i].self) continue;
        const auto span = columns_of(cam, views[i].camera.pose, robots[k], reach);
        if (span) nearby[i].push_back(*span);
      }
    const std::size_t rows = views.size() * static_cast<std::size_t>(cam.height);
    const auto render_rows = [&](const tbb::blocked_range<std::size_t>& r) {
      for (std::size_t row = r.begin(); row != r.end(); ++row) {
        const std::size_t vi = row / cam.height;
        render_row(cam, views[vi], nearby[vi], static_cast<int>(row % cam.height), out[vi]);
      }
    };
    // On one thread, without TBB: its arena would still wake a worker and
    // yield to it, a few per cent of a step for nothing.
    if (arena_.max_concurrency() == 1) render_rows(tbb::blocked_range<std::size_t>(0, rows));
    else arena_.execute([&] { tbb::parallel_for(tbb::blocked_range<std::size_t>(0, rows, 8), render_rows); });
  }

 private:
  /// Renders one image row in packets of 16 coherent rays (one AVX-512
  /// traversal, or two AVX2 ones, per packet).
  void render_row(const CameraModel& cam, const View& view, const std::vector<Span>& cyl, int v,
                  DepthImage& img) const {
    constexpr int kLanes = 16;
    const double th = view.camera.pose.theta;
    const float c = static_cast<float>(std::cos(th)), s = static_cast<float>(std::sin(th));
    const float o[3] = {static_cast<float>(view.camera.pose.x), static_cast<float>(view.camera.pose.y),
                        static_cast<float>(view.camera.height_m)};
    const float yc = static_cast<float>((v - cam.cy) / cam.fy);
    const float t_max = static_cast<float>(cam.row_reach(v, view.camera.height_m));
    RTCIntersectContext ctx;
    rtcInitIntersectContext(&ctx);
    ctx.flags = RTC_INTERSECT_CONTEXT_FLAG_COHERENT;
    for (int u0 = 0; u0 < cam.width; u0 += kLanes) {
      alignas(64) RTCRayHit16 rh;
      alignas(64) int valid[kLanes];
      for (int k = 0; k < kLanes; ++k) {
        const int u = u0 + k;
        valid[k] = u < cam.width ? -1 : 0;
        const float xc = static_cast<float>((u - cam.cx) / cam.fx);
        // Unnormalised so that its forward component is 1: then t is the depth.
        rh.ray.org_x[k] = o[0], rh.ray.org_y[k] = o[1], rh.ray.org_z[k] = o[2];
        rh.ray.dir_x[k] = c + xc * s, rh.ray.dir_y[k] = s - xc * c, rh.ray.dir_z[k] = -yc;
        rh.ray.tnear[k] = 0.0f;
        rh.ray.tfar[k] = t_max;
        rh.ray.mask[k] = 0xFFFFFFFF;
        rh.ray.flags[k] = 0;
        rh.ray.time[k] = 0.0f;
        rh.hit.geomID[k] = RTC_INVALID_GEOMETRY_ID;
      }
      rtcIntersect16(valid, scene_, &ctx, &rh);
      for (int k = 0; k < kLanes && u0 + k < cam.width; ++k) {
        const float d[3] = {rh.ray.dir_x[k], rh.ray.dir_y[k], rh.ray.dir_z[k]};
        float t = rh.hit.geomID[k] != RTC_INVALID_GEOMETRY_ID ? rh.ray.tfar[k] : std::numeric_limits<float>::infinity();
        for (const Span& sp : cyl)
          if (u0 + k >= sp.u0 && u0 + k <= sp.u1) t = hit_cylinder(o, d, sp.body, t);
        img[static_cast<std::size_t>(v) * cam.width + u0 + k] = t <= t_max ? t : 0.0f;
      }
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
