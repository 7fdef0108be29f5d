#pragma once
// The static scene as one Bullet BVH triangle-mesh shape, shared by the
// physics world and the plain-Bullet depth renderer. Internal to comap::sim.

#include <btBulletCollisionCommon.h>

#include <memory>

#include "comap/sim/camera.hpp"

namespace comap::sim {

/// Owns the triangles and the shape that points into them (so it is not copyable).
struct BulletSceneShape {
  explicit BulletSceneShape(const Scene& scene) : mesh(scene_mesh(scene)) {
    triangles = std::make_unique<btTriangleIndexVertexArray>(
        static_cast<int>(mesh.indices.size() / 3), reinterpret_cast<int*>(mesh.indices.data()),
        3 * static_cast<int>(sizeof(std::uint32_t)), static_cast<int>(mesh.vertices.size() / 3), mesh.vertices.data(),
        3 * static_cast<int>(sizeof(float)));
    shape = std::make_unique<btBvhTriangleMeshShape>(triangles.get(), true);
  }
  BulletSceneShape(const BulletSceneShape&) = delete;
  BulletSceneShape& operator=(const BulletSceneShape&) = delete;

  TriangleMesh mesh;
  std::unique_ptr<btTriangleIndexVertexArray> triangles;
  std::unique_ptr<btBvhTriangleMeshShape> shape;
};

}  // namespace comap::sim
