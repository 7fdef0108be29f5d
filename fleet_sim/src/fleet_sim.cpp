#include "comap/sim/fleet_sim.hpp"

#include "comap/core/depth_mm.hpp"

#include <btBulletDynamicsCommon.h>

#include <algorithm>
#include <cmath>
#include <limits>

#include "bullet_scene.hpp"
#include "comap/sim/scene_analysis.hpp"

namespace comap::sim {

// Robot bodies float a hair above the floor so they never rub against it:
// the world has no gravity and robots move in the plane only.
constexpr double kFloorGap = 0.01;
// Two robots may not spawn closer than this beyond touching.
constexpr double kSpawnClearance = 0.05;

// The robots' world. The static scene's BVH, which is what costs to build,
// lives outside it: a reset builds a fresh world around the same shape, so
// nothing the last episode left in Bullet's caches (its pair cache, its
// broadphase tree) can make the next one differ from a fresh simulator's.
struct FleetSim::Physics {
  explicit Physics(BulletSceneShape& statics_shape)
      : dispatcher(&collision_config), world(&dispatcher, &broadphase, &solver, &collision_config) {
    world.setGravity(btVector3(0, 0, 0));
    btRigidBody::btRigidBodyConstructionInfo info(0.0, nullptr, statics_shape.shape.get());
    info.m_friction = 0.0;
    statics = std::make_unique<btRigidBody>(info);
    world.addRigidBody(statics.get());
  }
  ~Physics() { world.removeRigidBody(statics.get()); }

  btDefaultCollisionConfiguration collision_config;
  btCollisionDispatcher dispatcher;
  btDbvtBroadphase broadphase;
  btSequentialImpulseConstraintSolver solver;
  btDiscreteDynamicsWorld world;
  std::unique_ptr<btRigidBody> statics;
};

struct FleetSim::Robot {
  RobotState state;
  Rng noise;
  std::unique_ptr<btCylinderShapeZ> shape;
  std::unique_ptr<btDefaultMotionState> motion;
  std::unique_ptr<btRigidBody> body;
  // The current step's command.
  btVector3 velocity{0, 0, 0};
  double yaw_rate{0};
  bool blocked{false};
};

namespace {

Pose2 pose_of(const btRigidBody& body) {
  const btTransform& t = body.getWorldTransform();
  btScalar yaw, pitch, roll;
  t.getBasis().getEulerZYX(yaw, pitch, roll);
  return Pose2(t.getOrigin().x(), t.getOrigin().y(), yaw);
}

/// The camera with its rays cut where nothing reads the depth any more
/// (sim.depth_reach "mapping"): the mapper maps no point beyond
/// mapping.range_m nor above robot height + mapping.head_offset_m, and
/// counts a ray with no return as free to the range, as it does one whose
/// hit lies beyond. The margins (1 % and 1 cm) keep every hit it reads, after
/// the depth's rounding to millimetres too, so the map is the same as with
/// every ray traced to the camera's range.
CameraModel traced_camera(const CameraModel& camera, const Config& c) {
  CameraModel traced = camera;
  if (c.sim.depth_reach != "mapping") return traced;
  traced.max_range_m = std::min(camera.max_range_m, 1.01 * c.mapping.range_m + 0.01);
  traced.ceiling_m = c.robot.height_m + c.mapping.head_offset_m + 0.01;
  return traced;
}

std::string format_xy(Point2 p) {
  // Built with append: GCC 12 warns falsely (-Wrestrict) on "literal" + std::string&&.
  std::string s = "(";
  s.append(format_number(std::round(p.x * 1000) / 1000)).append(", ");
  s.append(format_number(std::round(p.y * 1000) / 1000)).append(")");
  return s;
}

}  // namespace

FleetSim::FleetSim(Scene scene, const Config& config)
    : scene_(std::move(scene)),
      config_(config),
      camera_(CameraModel::from_config(config.camera)),
      traced_camera_(traced_camera(camera_, config)),
      rng_(config.seed),
      statics_shape_(std::make_unique<BulletSceneShape>(scene_)),
      physics_(std::make_unique<Physics>(*statics_shape_)),
      renderer_(make_renderer(config.sim.renderer, scene_, RendererOptions{config.sim.threads})) {
  body_free_ = body_free_centres(rasterize(scene_.boxes, scene_.grid, 0.0, config_.robot.height_m), config_.robot.radius_m);
}

FleetSim::~FleetSim() {
  for (auto& r : robots_) physics_->world.removeRigidBody(r->body.get());
}

void FleetSim::reset(std::uint64_t seed) {
  for (auto& r : robots_) physics_->world.removeRigidBody(r->body.get());
  robots_.clear();
  physics_.reset();  // the old world goes before the new one takes the static body's shape
  physics_ = std::make_unique<Physics>(*statics_shape_);
  config_.seed = seed;
  rng_ = Rng(seed);
  robots_added_ = 0;
  step_ = 0;
}

std::vector<RobotId> FleetSim::robot_ids() const {
  std::vector<RobotId> ids;
  for (const auto& r : robots_) ids.push_back(r->state.id);
  return ids;
}

std::size_t FleetSim::robot_count() const { return robots_.size(); }

std::optional<RobotState> FleetSim::robot(const RobotId& id) const {
  for (const auto& r : robots_)
    if (r->state.id == id) return r->state;
  return std::nullopt;
}

Result<void> FleetSim::check_pose_free(const Pose2& pose) const {
  if (!pose.is_finite()) return make_error(ErrorCode::kInvalidArgument, "spawn pose is not finite");
  const Cell c = scene_.grid.world_to_cell(pose.translation());
  if (!scene_.grid.contains(c))
    return make_error(ErrorCode::kOutOfRange, "spawn at " + format_xy(pose.translation()) + ": outside the scene");
  if (!body_free_[c])
    return make_error(ErrorCode::kInvalidArgument,
                      "spawn at " + format_xy(pose.translation()) + ": the robot body would overlap an obstacle");
  const double min_gap = 2 * config_.robot.radius_m + kSpawnClearance;
  for (const auto& r : robots_)
    if ((r->state.pose.translation() - pose.translation()).norm() < min_gap)
      return make_error(ErrorCode::kInvalidArgument, "spawn at " + format_xy(pose.translation()) +
                                                         ": overlaps robot '" + r->state.id.str() + "'");
  return {};
}

std::vector<double> FleetSim::geodesic_from(Point2 start, double max_distance) const {
  // A path a robot body can drive: through body-free centres.
  const auto& g = scene_.grid;
  GridMap<std::uint8_t> seed(g, 0), blocked(g, 0);
  const Cell s = g.world_to_cell(start);
  if (!g.contains(s)) return std::vector<double>(g.cell_count(), std::numeric_limits<double>::infinity());
  seed[s] = 1;
  for (std::size_t i = 0; i < g.cell_count(); ++i) blocked.data()[i] = !body_free_.data()[i] && i != g.index(s);
  return path_distances(seed, blocked, max_distance);
}

Result<Pose2> FleetSim::choose_spawn_pose(const SpawnRequest& request, Rng& rng) const {
  if (request.pose) {
    auto ok = check_pose_free(*request.pose);
    if (!ok) return ok.error();
    return *request.pose;
  }
  const auto& g = scene_.grid;
  // Cells that must lie within the spawn radius: of `near`, or of every robot.
  std::vector<Point2> anchors;
  if (request.near) {
    const auto r = robot(*request.near);
    if (!r) return make_error(ErrorCode::kNotFound, "spawn near '" + request.near->str() + "': no such robot");
    anchors.push_back(r->pose.translation());
  } else {
    for (const auto& r : robots_) anchors.push_back(r->state.pose.translation());
  }
  // Geodesic distance to the farthest and to the nearest anchor, per cell.
  std::vector<double> farthest(g.cell_count(), 0.0);
  std::vector<double> nearest(g.cell_count(), anchors.empty() ? 0.0 : std::numeric_limits<double>::infinity());
  for (const Point2& a : anchors) {
    const auto d = geodesic_from(a, config_.episode.spawn_radius_m);
    for (std::size_t i = 0; i < d.size(); ++i) farthest[i] = std::max(farthest[i], d[i]), nearest[i] = std::min(nearest[i], d[i]);
  }
  auto spots = [&](const std::vector<double>& dist) {
    std::vector<std::size_t> out;
    for (std::size_t i = 0; i < g.cell_count(); ++i) {
      if (!scene_.spawn_region.data()[i] || !std::isfinite(dist[i])) continue;
      const Point2 c = g.cell_center(g.cell_of_index(i));
      if (check_pose_free(Pose2(c.x, c.y, 0.0))) out.push_back(i);
    }
    return out;
  };
  // Within the radius of every robot (the paper's start); once the fleet is
  // too large for that, within the radius of at least one, so it stays one group.
  std::vector<std::size_t> candidates = spots(farthest);
  if (candidates.empty() && anchors.size() > 1) candidates = spots(nearest);
  if (candidates.empty())
    return make_error(ErrorCode::kFailedPrecondition,
                      anchors.empty() ? std::string("no free spot in the scene to spawn a robot")
                                      : "no free spot within " + format_number(config_.episode.spawn_radius_m) +
                                            " m geodesic of " + (request.near ? "'" + request.near->str() + "'" : "any robot"));
  const std::size_t pick = candidates[rng.uniform_int(0, static_cast<std::int64_t>(candidates.size()) - 1)];
  const Point2 c = g.cell_center(g.cell_of_index(pick));
  return Pose2(c.x, c.y, rng.uniform(-std::numbers::pi, std::numbers::pi));
}

Result<RobotId> FleetSim::add_robot(const SpawnRequest& request) {
  RobotId id;
  if (request.id) {
    if (auto ok = make_robot_id(request.id->str(), "spawn"); !ok) return ok.error();
    if (robot(*request.id)) return make_error(ErrorCode::kAlreadyExists, "robot '" + request.id->str() + "' already exists");
    id = *request.id;
  } else {
    for (std::uint64_t n = robots_added_;; ++n)
      if (!robot(RobotId("robot_" + std::to_string(n)))) {
        id = RobotId("robot_" + std::to_string(n));
        break;
      }
  }
  // Each robot draws its spawn and noise from its own stream, so one robot
  // joining never changes another's noise.
  Rng robot_rng = rng_.fork(robots_added_);
  auto pose = choose_spawn_pose(request, robot_rng);
  if (!pose) return pose.error();

  auto r = std::make_unique<Robot>();
  r->state.id = id;
  r->state.pose = *pose;
  r->noise = robot_rng.fork(1);
  const auto& rc = config_.robot;
  r->shape = std::make_unique<btCylinderShapeZ>(btVector3(rc.radius_m, rc.radius_m, 0.5 * (rc.height_m - kFloorGap)));
  btTransform start;
  start.setIdentity();
  start.setOrigin(btVector3(pose->x, pose->y, kFloorGap + 0.5 * (rc.height_m - kFloorGap)));
  start.setRotation(btQuaternion(btVector3(0, 0, 1), pose->theta));
  r->motion = std::make_unique<btDefaultMotionState>(start);
  const double mass = 5.0;
  btVector3 inertia;
  r->shape->calculateLocalInertia(mass, inertia);
  btRigidBody::btRigidBodyConstructionInfo info(mass, r->motion.get(), r->shape.get(), inertia);
  info.m_friction = 0.0;  // robots slide along what they touch instead of sticking to it
  info.m_restitution = 0.0;
  r->body = std::make_unique<btRigidBody>(info);
  r->body->setLinearFactor(btVector3(1, 1, 0));
  r->body->setAngularFactor(btVector3(0, 0, 1));
  r->body->setActivationState(DISABLE_DEACTIVATION);
  physics_->world.addRigidBody(r->body.get());
  robots_.push_back(std::move(r));
  ++robots_added_;
  return id;
}

Result<void> FleetSim::remove_robot(const RobotId& id) {
  auto it = std::find_if(robots_.begin(), robots_.end(), [&](const auto& r) { return r->state.id == id; });
  if (it == robots_.end()) return make_error(ErrorCode::kNotFound, "remove '" + id.str() + "': no such robot");
  physics_->world.removeRigidBody((*it)->body.get());
  robots_.erase(it);
  return {};
}

StepReport FleetSim::step(const std::map<RobotId, Action>& actions) {
  StepReport report;
  for (const auto& [id, action] : actions)
    if (!robot(id)) report.unknown_ids.push_back(id);

  const auto& rc = config_.robot;
  const double duration = config_.sim.step_duration_s;
  std::vector<Pose2> before;
  std::vector<double> commanded;  // forward distance asked for, per robot
  for (auto& r : robots_) {
    const auto it = actions.find(r->state.id);
    const Action a = it == actions.end() ? Action::kStop : it->second;
    r->state.last_action = a;
    r->velocity = btVector3(0, 0, 0);
    r->yaw_rate = 0;
    r->blocked = false;
    double distance = 0;
    const bool noisy = rc.actuation_noise;
    if (a == Action::kMoveForward) {
      distance = std::max(0.0, rc.forward_step_m + (noisy ? r->noise.normal(0, rc.forward_noise_std_m) : 0.0));
      const double th = r->state.pose.theta;
      r->velocity = btVector3(std::cos(th), std::sin(th), 0) * (distance / duration);
    } else if (a == Action::kTurnLeft || a == Action::kTurnRight) {
      const double turn = deg_to_rad(rc.turn_step_deg + (noisy ? r->noise.normal(0, rc.turn_noise_std_deg) : 0.0));
      r->yaw_rate = (a == Action::kTurnLeft ? turn : -turn) / duration;
    }
    before.push_back(r->state.pose);
    commanded.push_back(distance);
  }

  const int substeps = config_.sim.physics_substeps;
  const double dt = duration / substeps;
  for (int k = 0; k < substeps; ++k) {
    // Motors hold the commanded velocity (or stillness) against whatever pushed the body.
    for (auto& r : robots_) {
      r->body->setLinearVelocity(r->velocity);
      r->body->setAngularVelocity(btVector3(0, 0, r->yaw_rate));
    }
    physics_->world.stepSimulation(dt, 0, dt);
    // A contact ahead of a robot that is driving forward blocks it.
    auto& dispatcher = physics_->dispatcher;
    for (int m = 0; m < dispatcher.getNumManifolds(); ++m) {
      const btPersistentManifold* mf = dispatcher.getManifoldByIndexInternal(m);
      for (auto& r : robots_) {
        if (r->velocity.length2() == 0 || (mf->getBody0() != r->body.get() && mf->getBody1() != r->body.get())) continue;
        const btVector3 centre = r->body->getWorldTransform().getOrigin();
        const btVector3 heading = r->velocity.normalized();
        for (int p = 0; p < mf->getNumContacts(); ++p) {
          const btManifoldPoint& pt = mf->getContactPoint(p);
          if (pt.getDistance() > 0.002) continue;
          const btVector3 at = mf->getBody0() == r->body.get() ? pt.getPositionWorldOnA() : pt.getPositionWorldOnB();
          btVector3 rel = at - centre;
          rel.setZ(0);
          if (rel.dot(heading) > 0.3 * rc.radius_m) r->blocked = true;
        }
      }
    }
  }

  for (std::size_t i = 0; i < robots_.size(); ++i) {
    auto& r = *robots_[i];
    r.body->setLinearVelocity(btVector3(0, 0, 0));
    r.body->setAngularVelocity(btVector3(0, 0, 0));
    r.state.pose = pose_of(*r.body);
    const double moved = (r.state.pose.translation() - before[i].translation()).norm();
    r.state.bumped = commanded[i] > 0 && (r.blocked || moved < 0.5 * commanded[i]);
    ++r.state.steps_alive;
  }
  report.step = ++step_;
  return report;
}

std::vector<Observation> FleetSim::observe() {
  std::vector<Cylinder> bodies;
  std::vector<View> views;
  for (std::size_t i = 0; i < robots_.size(); ++i) {
    const auto& s = robots_[i]->state;
    bodies.push_back({s.pose.translation(), config_.robot.radius_m, config_.robot.height_m});
    views.push_back({{s.pose, config_.camera.mount_height_m}, static_cast<int>(i)});
  }
  std::vector<DepthImage> images;
  renderer_->render(traced_camera_, views, bodies, images);
  std::vector<Observation> obs;
  for (std::size_t i = 0; i < robots_.size(); ++i) {
    for (float& d : images[i]) d = round_depth_to_mm(d);  // what a depth camera, and sensor/depth, carries
    const auto& s = robots_[i]->state;
    obs.push_back({s.id, step_, s.pose, views[i].camera, s.bumped, std::move(images[i])});
  }
  return obs;
}

}  // namespace comap::sim
