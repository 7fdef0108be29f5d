// comap-robot: a robot's own process, for a body the simulator gives it.
//
// It announces the robot on fleet/robots and holds that instance for as long
// as it lives: the fleet counts the robot while this process does. Stopped
// (SIGINT, SIGTERM) it disposes the instance and the robot leaves; killed
// (kill -9, a crash) its liveliness lapses within 2 s and the robot is lost:
// either way the simulator removes the body and the planner gives its goal
// to the others. Meanwhile it follows what the services tell the robot (its
// goals on plan/goals, its actions on control/actions) and logs them.
//
// It is the seam for real robots: a real platform's bridge announces itself
// the same way and publishes its own sensor/depth and state/pose.
#include <CLI/CLI.hpp>
#include <spdlog/spdlog.h>

#include <chrono>
#include <algorithm>
#include <optional>
#include <thread>

#include "comap/core/version.hpp"
#include "comap/dds/convert.hpp"
#include "comap/dds/node.hpp"
#include "comap/dds/roster.hpp"
#include "comap/dds/topics.hpp"
#include "comap/msg/fleetPubSubTypes.h"
#include "comap/msg/planPubSubTypes.h"
#include "comap/msg/simPubSubTypes.h"
#include "comap/sim/camera.hpp"

using namespace std::chrono_literals;

namespace comap {
namespace {

struct RobotArgs {
  dds::NodeArgs node;
  std::string id;
  std::string source{"comap-robot"};
};

class RobotProcess {
 public:
  RobotProcess(const RobotArgs& args, const Config& config)
      : args_(args),
        id_(args.id),
        participant_(args.node.domain, "comap-robot-" + args.id, args.node.profile),
        health_(participant_, "robot-" + args.id, "robot", args.node.health_every, &rejected_) {
    namespace t = dds::topics;
    info_w_ = std::make_unique<dds::Writer<msg::RobotInfoPubSubType>>(participant_, t::kRobots, t::presence());
    reply_r_ = std::make_unique<dds::Reader<msg::FleetReplyPubSubType>>(participant_, t::kFleetReply, t::stream());
    clock_r_ = std::make_unique<dds::Reader<msg::SimTickPubSubType>>(participant_, t::kClock, t::steps());
    goals_r_ = std::make_unique<dds::Reader<msg::GoalAssignmentPubSubType>>(
        participant_, t::kGoals, t::in(t::state_stream(), t::robot_partition(args.id)));
    actions_r_ = std::make_unique<dds::Reader<msg::ActionCommandPubSubType>>(
        participant_, t::kActions, t::in(t::steps(), t::robot_partition(args.id)));
    waiter_.add(*reply_r_);
    waiter_.add(*clock_r_);
    waiter_.add(*goals_r_);
    waiter_.add(*actions_r_);
    info_.robot_id(id_.str());
    info_.source(args.source);
    info_.body().radius_m(config.robot.radius_m);
    info_.body().height_m(config.robot.height_m);
    const auto camera = sim::CameraModel::from_config(config.camera);  // the body's simulated camera
    info_.camera().width(static_cast<std::uint16_t>(camera.width));
    info_.camera().height(static_cast<std::uint16_t>(camera.height));
    info_.camera().fx(camera.fx), info_.camera().fy(camera.fy), info_.camera().cx(camera.cx), info_.camera().cy(camera.cy);
    info_.camera().max_range_m(camera.max_range_m);
    info_.camera().mount_height_m(config.camera.mount_height_m);
    info_.state(msg::ROBOT_ACTIVE);
  }

  int run() {
    info_w_->write(info_);
    spdlog::info("robot '{}' announced on fleet/robots (source '{}'); waiting for the simulator", id_.str(),
                 args_.source);
    while (!dds::stop_requested()) {
      if (auto refused = take_reply()) {
        spdlog::error("the simulator refused robot '{}': {}", id_.str(), *refused);
        return 1;
      }
      take_ticks();
      take_goals();
      while (auto a = dds::take_checked(*actions_r_, rejected_))
        if (a->robot_id() == id_.str()) ++actions_;
      char detail[160];
      if (goal_) std::snprintf(detail, sizeof detail, "goal (%.2f, %.2f), %d actions", goal_->x, goal_->y, actions_);
      else std::snprintf(detail, sizeof detail, "no goal, %d actions", actions_);
      health_.report(episode_, static_cast<std::uint32_t>(std::max(step_, 0)),
                     joined_step_ < 0 ? "waiting" : "running", rejected_.count(), detail);
      waiter_.wait(50ms);
    }
    info_w_->dispose(info_);  // the robot leaves the fleet
    spdlog::info("robot '{}' left the fleet", id_.str());
    return 0;
  }

 private:
  /// The simulator's answer to our announcement: nullopt while none, or it took us.
  std::optional<std::string> take_reply() {
    while (auto r = dds::take_checked(*reply_r_, rejected_)) {
      if (r->request_id() != dds::roster_request_id(id_)) continue;
      if (!r->ok()) return r->error();
      spdlog::info("the simulator gave robot '{}' a body", id_.str());
    }
    return std::nullopt;
  }

  void take_ticks() {
    while (auto t = dds::take_checked(*clock_r_, rejected_)) {
      const bool listed = std::find(t->robots_alive().begin(), t->robots_alive().end(), id_.str()) !=
                          t->robots_alive().end();
      episode_ = t->episode();
      step_ = static_cast<int>(t->step());
      if (listed && joined_step_ < 0) {
        joined_step_ = step_;
        spdlog::info("in the fleet from step {} of episode {}", step_, episode_);
      }
    }
  }

  void take_goals() {
    while (auto g = dds::take_checked(*goals_r_, rejected_)) {
      if (g->robot_id() != id_.str()) continue;
      if (!g->has_goal()) {
        if (goal_) spdlog::info("step {}: no goal (cycle {})", g->step(), g->cycle());
        goal_.reset();
        continue;
      }
      auto p = dds::from_msg(g->goal(), "plan/goals for '" + id_.str() + "'");
      if (!p) {
        rejected_.reject(dds::reason::kNotFinite, p.error().message);
        continue;
      }
      if (!goal_ || (*goal_ - *p).norm() > 1e-6)
        spdlog::info("step {}: goal ({:.2f}, {:.2f}) from {} (cycle {})", g->step(), p->x, p->y, g->planner(),
                     g->cycle());
      goal_ = *p;
    }
  }

  RobotArgs args_;
  RobotId id_;
  dds::Participant participant_;
  dds::Health health_;
  dds::Rejections rejected_;
  msg::RobotInfo info_;
  std::unique_ptr<dds::Writer<msg::RobotInfoPubSubType>> info_w_;
  std::unique_ptr<dds::Reader<msg::FleetReplyPubSubType>> reply_r_;
  std::unique_ptr<dds::Reader<msg::SimTickPubSubType>> clock_r_;
  std::unique_ptr<dds::Reader<msg::GoalAssignmentPubSubType>> goals_r_;
  std::unique_ptr<dds::Reader<msg::ActionCommandPubSubType>> actions_r_;
  dds::Waiter waiter_;
  std::optional<Point2> goal_;
  std::uint32_t episode_{0};
  int step_{-1};
  int joined_step_{-1};
  int actions_{0};
};

}  // namespace
}  // namespace comap

int main(int argc, char** argv) {
  comap::RobotArgs args;
  CLI::App app{"comap-robot: a robot's own process; the fleet counts the robot while it runs"};
  // Every option's default in --help; set before the options are added.
  app.option_defaults()->always_capture_default();
  app.set_version_flag("--version", comap::version_line("comap-robot"));
  args.node.add_to(app);
  app.add_option("--id", args.id, "the robot's id")->required();
  app.add_option("--source", args.source, "what announces it (fleet/robots source; not 'sim')");
  CLI11_PARSE(app, argc, argv);
  return comap::dds::run_node(
      "comap-robot", args.node,
      [&](const comap::Config& config) {
        comap::RobotProcess robot(args, config);
        return robot.run();
      },
      [&](comap::Config&) {
        if (auto id = comap::dds::robot_id_from_msg(args.id, "--id"); !id) throw comap::Exception(id.error());
        if (args.source == "sim")
          throw comap::Exception(comap::ErrorCode::kInvalidArgument, "--source 'sim' is the simulator's own robots'");
      });
}
