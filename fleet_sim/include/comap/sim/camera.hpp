#pragma once
// Pinhole depth cameras and the renderers that fill their images.
//
// Camera frame: x right, y down, z forward (optical axis), mounted level on
// the robot, facing the robot's heading. Depth is the distance along the
// optical axis in metres (a z-buffer, as iGibson's depth), 0 where nothing is
// hit within max_range. Pixel (u, v) has row v from the top of the image.

#include <cstdint>
#include <limits>
#include <memory>
#include <string>
#include <vector>

#include "comap/core/config.hpp"
#include "comap/core/pose2.hpp"
#include "comap/core/scene.hpp"

namespace comap::sim {

struct CameraModel {
  int width{96};
  int height{96};
  double fx{48.0}, fy{48.0};  ///< focal lengths in pixels
  double cx{47.5}, cy{47.5};  ///< principal point in pixels
  double max_range_m{10.0};
  /// Rays are traced no higher than this above the floor: an upward ray
  /// stops where it crosses it, and a pixel whose hit lies beyond is 0 (no
  /// return), as one beyond max_range_m is. Infinity: every ray to max_range_m.
  double ceiling_m{std::numeric_limits<double>::infinity()};

  /// The depth at which the ray of image row v, from a camera at camera_height_m, stops.
  double row_reach(int v, double camera_height_m) const;

  /// Square pixels, principal point at the image centre, fx from the horizontal FOV.
  static CameraModel from_config(const CameraConfig& c);
};

/// Where a camera is: its ground position and heading, and its height above the floor.
struct CameraPose {
  Pose2 pose;
  double height_m{0.5};
};

/// A robot body as the cameras see it: an upright cylinder on the floor.
struct Cylinder {
  Point2 center;
  double radius_m{0.18};
  double height_m{0.5};
};

/// One image to render: the camera, and which cylinder (if any) is its own body.
struct View {
  CameraPose camera;
  int self{-1};  ///< index into the cylinders passed to render(), or -1
};

using DepthImage = std::vector<float>;  ///< row-major, width x height

/// Renders depth against a static scene plus robot cylinders. One interface,
/// two backends: "embree" (Embree BVH + analytic cylinders, threaded) and
/// "bullet" (plain btCollisionWorld::rayTest per pixel, one thread: the anchor).
class DepthRenderer {
 public:
  virtual ~DepthRenderer() = default;
  /// Fills out[i] (resized to width x height) for views[i]. Thread-compatible:
  /// one call at a time per renderer.
  virtual void render(const CameraModel& camera, const std::vector<View>& views,
                      const std::vector<Cylinder>& robots, std::vector<DepthImage>& out) = 0;
  virtual std::string name() const = 0;
};

struct RendererOptions {
  int threads{0};  ///< 0 = every core (embree only)
};

/// Builds the renderer `name` ("embree" or "bullet") for the scene's boxes and
/// floor; throws comap::Exception for an unknown name, listing the valid ones.
std::unique_ptr<DepthRenderer> make_renderer(const std::string& name, const Scene& scene,
                                             const RendererOptions& options = {});

/// The scene as triangles (boxes and the floor quad under the scene's grid),
/// shared by every backend so they see the same geometry.
struct TriangleMesh {
  std::vector<float> vertices;       ///< x, y, z per vertex
  std::vector<std::uint32_t> indices;  ///< three per triangle
};
TriangleMesh scene_mesh(const Scene& scene);

}  // namespace comap::sim
