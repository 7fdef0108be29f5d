#include "comap/sim/camera.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "comap/core/result.hpp"

#include "comap/sim/scene_analysis.hpp"
#include "comap/core/rng.hpp"
#include "comap/sim/scene_generator.hpp"

namespace comap::sim {
namespace {

/// A 6 x 4 m room whose +x wall's inner face is at x = 2.
Scene room() {
  return scene_from_boxes("room", {{-4.1, -2.1, 0, 2.1, -2.0, 2.5},
                                   {-4.1, 2.0, 0, 2.1, 2.1, 2.5},
                                   {-4.1, -2.0, 0, -4.0, 2.0, 2.5},
                                   {2.0, -2.0, 0, 2.1, 2.0, 2.5}});
}

class Renderers : public ::testing::TestWithParam<std::string> {};

TEST_P(Renderers, WallAheadHasConstantPlanarDepth) {
  const auto renderer = make_renderer(GetParam(), room());
  const CameraModel cam = CameraModel::from_config({});
  std::vector<DepthImage> out;
  renderer->render(cam, {View{{Pose2(0, 0, 0), 0.5}, -1}}, {}, out);
  ASSERT_EQ(out.size(), 1u);
  ASSERT_EQ(out[0].size(), 96u * 96u);
  // Rows above the horizon that hit the +x wall all read 2.0 m (depth along the axis, not ray length).
  for (int u = 30; u < 66; ++u) EXPECT_NEAR(out[0][40 * 96 + u], 2.0, 1e-3) << "u=" << u;
  // The bottom row sees the floor: depth = mount height * fy / (v - cy).
  EXPECT_NEAR(out[0][95 * 96 + 48], 0.5 * cam.fy / (95 - cam.cy), 1e-3);
}

TEST_P(Renderers, SeesOtherRobotsButNotItsOwnBody) {
  const auto renderer = make_renderer(GetParam(), room());
  const CameraModel cam = CameraModel::from_config({});
  const std::vector<Cylinder> robots{{{0.0, 0.0}, 0.18, 0.5}, {{1.0, 0.0}, 0.18, 0.5}};
  std::vector<DepthImage> out;
  renderer->render(cam, {View{{Pose2(0, 0, 0), 0.5}, 0}}, robots, out);
  // Straight ahead, slightly below the horizon: the other robot's side at x = 0.82.
  EXPECT_NEAR(out[0][50 * 96 + 48], 0.82, 2e-3);
  // Without the other robot the same pixel sees the floor at 0.5 * fy / (50 - cy) or the wall.
  renderer->render(cam, {View{{Pose2(0, 0, 0), 0.5}, 0}}, {robots[0]}, out);
  EXPECT_GT(out[0][50 * 96 + 48], 1.9);
}

TEST_P(Renderers, NothingWithinRangeReadsZero) {
  const auto renderer = make_renderer(GetParam(), room());
  CameraConfig cc;
  cc.max_range_m = 1.0;
  const CameraModel cam = CameraModel::from_config(cc);
  std::vector<DepthImage> out;
  renderer->render(cam, {View{{Pose2(0, 0, 0), 0.5}, -1}}, {}, out);
  EXPECT_EQ(out[0][40 * 96 + 48], 0.0f);  // the wall at 2 m is out of range
  EXPECT_GT(out[0][95 * 96 + 48], 0.0f);  // the floor right ahead is not
}

INSTANTIATE_TEST_SUITE_P(Backends, Renderers, ::testing::Values("embree", "bullet"));

TEST(Renderers, EmbreeAndBulletAgreeWithinOneCentimetre) {
  const Scene scene = generate_scene("gibson-middle", 3);
  const auto embree = make_renderer("embree", scene), bullet = make_renderer("bullet", scene);
  const CameraModel cam = CameraModel::from_config({});
  Rng rng(8);
  std::vector<Cylinder> robots;
  std::vector<View> views;
  const auto& g = scene.grid;
  for (std::size_t i = 0; i < g.cell_count() && robots.size() < 6; i += 997)
    if (scene.spawn_region.data()[i]) {
      const Point2 c = g.cell_center(g.cell_of_index(i));
      views.push_back({{Pose2(c.x, c.y, rng.uniform(-3.14, 3.14)), 0.5}, static_cast<int>(robots.size())});
      robots.push_back({c, 0.18, 0.5});
    }
  ASSERT_GE(views.size(), 3u);
  std::vector<DepthImage> a, b;
  embree->render(cam, views, robots, a);
  bullet->render(cam, views, robots, b);
  std::size_t compared = 0, differing = 0;
  for (std::size_t v = 0; v < views.size(); ++v)
    for (std::size_t p = 0; p < a[v].size(); ++p) {
      ++compared;
      const bool both_none = a[v][p] == 0.0f && b[v][p] == 0.0f;
      if (!both_none && std::abs(a[v][p] - b[v][p]) > 0.01f) ++differing;
    }
  // Rays that graze an edge may land on either side of it in float arithmetic;
  // everything else must agree within 1 cm.
  EXPECT_LE(differing, compared / 2000) << differing << " of " << compared << " pixels differ by more than 1 cm";
}

TEST(Renderers, UnknownNameListsTheValidOnes) {
  EXPECT_THAT([] { make_renderer("optix", room()); },
              ::testing::ThrowsMessage<Exception>(::testing::HasSubstr("valid: embree, bullet")));
}

}  // namespace
}  // namespace comap::sim
