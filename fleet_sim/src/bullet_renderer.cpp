// Depth by plain Bullet: one btCollisionWorld::rayTest per pixel against the
// same triangles as every backend (a BVH triangle mesh) and one cylinder
// object per robot. Single-threaded on purpose: it is the anchor the fast
// backend is measured against, and a second opinion on its depth.
#include <btBulletCollisionCommon.h>

#include <cmath>
#include <memory>
#include <vector>

#include "bullet_scene.hpp"
#include "comap/sim/camera.hpp"

namespace comap::sim {
namespace {

/// The closest hit, skipping the camera's own body.
struct SkipSelf : btCollisionWorld::ClosestRayResultCallback {
  SkipSelf(const btVector3& from, const btVector3& to, const btCollisionObject* self)
      : ClosestRayResultCallback(from, to), self_(self) {}
  bool needsCollision(btBroadphaseProxy* proxy) const override {
    if (self_ && proxy->m_clientObject == self_) return false;
    return ClosestRayResultCallback::needsCollision(proxy);
  }
  const btCollisionObject* self_;
};

class BulletRenderer final : public DepthRenderer {
 public:
  explicit BulletRenderer(const Scene& scene)
      : statics_(scene), dispatcher_(&config_), world_(&dispatcher_, &broadphase_, &config_) {
    static_object_.setCollisionShape(statics_.shape.get());
    world_.addCollisionObject(&static_object_);
  }
  ~BulletRenderer() override {
    for (auto& r : robots_) world_.removeCollisionObject(r.object.get());
    world_.removeCollisionObject(&static_object_);
  }

  std::string name() const override { return "bullet"; }

  void render(const CameraModel& cam, const std::vector<View>& views, const std::vector<Cylinder>& robots,
              std::vector<DepthImage>& out) override {
    sync_robots(robots);
    out.resize(views.size());
    for (std::size_t i = 0; i < views.size(); ++i) {
      DepthImage& img = out[i];
      img.assign(static_cast<std::size_t>(cam.width) * cam.height, 0.0f);
      const View& view = views[i];
      const btCollisionObject* self = view.self >= 0 ? robots_[view.self].object.get() : nullptr;
      const double c = std::cos(view.camera.pose.theta), s = std::sin(view.camera.pose.theta);
      const btVector3 from(view.camera.pose.x, view.camera.pose.y, view.camera.height_m);
      for (int v = 0; v < cam.height; ++v) {
        const double reach = cam.row_reach(v, view.camera.height_m);
        if (reach <= 0) continue;
        for (int u = 0; u < cam.width; ++u) {
          const double xc = (u - cam.cx) / cam.fx, yc = (v - cam.cy) / cam.fy;
          const btVector3 dir(c + xc * s, s - xc * c, -yc);  // forward component 1: t is depth
          const btVector3 to = from + dir * reach;
          SkipSelf hit(from, to, self);
          world_.rayTest(from, to, hit);
          if (hit.hasHit()) img[static_cast<std::size_t>(v) * cam.width + u] = static_cast<float>(hit.m_closestHitFraction * reach);
        }
      }
    }
  }

 private:
  struct Body {
    std::unique_ptr<btCylinderShapeZ> shape;
    std::unique_ptr<btCollisionObject> object;
    double radius, height;
  };

  void sync_robots(const std::vector<Cylinder>& robots) {
    while (robots_.size() > robots.size()) {
      world_.removeCollisionObject(robots_.back().object.get());
      robots_.pop_back();
    }
    for (std::size_t i = 0; i < robots.size(); ++i) {
      const Cylinder& c = robots[i];
      if (i == robots_.size() || robots_[i].radius != c.radius_m || robots_[i].height != c.height_m) {
        Body b{std::make_unique<btCylinderShapeZ>(btVector3(c.radius_m, c.radius_m, 0.5 * c.height_m)),
               std::make_unique<btCollisionObject>(), c.radius_m, c.height_m};
        b.shape->setMargin(0.0);  // a margin would round the cylinder's edges
        b.object->setCollisionShape(b.shape.get());
        if (i < robots_.size()) {
          world_.removeCollisionObject(robots_[i].object.get());
          robots_[i] = std::move(b);
        } else {
          robots_.push_back(std::move(b));
        }
        world_.addCollisionObject(robots_[i].object.get());
      }
      btTransform t;
      t.setIdentity();
      t.setOrigin(btVector3(c.center.x, c.center.y, 0.5 * c.height_m));
      robots_[i].object->setWorldTransform(t);
    }
    world_.updateAabbs();
  }

  BulletSceneShape statics_;
  btDefaultCollisionConfiguration config_;
  btCollisionDispatcher dispatcher_;
  btDbvtBroadphase broadphase_;
  btCollisionWorld world_;
  btCollisionObject static_object_;
  std::vector<Body> robots_;
};

}  // namespace

std::unique_ptr<DepthRenderer> make_bullet_renderer(const Scene& scene) {
  return std::make_unique<BulletRenderer>(scene);
}

}  // namespace comap::sim
