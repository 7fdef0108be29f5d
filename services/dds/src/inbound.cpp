#include "comap/dds/inbound.hpp"

#include <spdlog/spdlog.h>

#include <chrono>
#include <cmath>
#include <cstdio>

#include "comap/core/config.hpp"
#include "comap/core/ids.hpp"
#include "comap/core/map_codec.hpp"

namespace comap::dds {

namespace {

using Checked = std::optional<Rejection>;

/// Checks run in order; the first that fails names the message.
class Check {
 public:
  explicit Check(std::string what) : what_(std::move(what)) {}

  Check& id(const std::string& field, const std::string& value, bool may_be_empty = false) {
    if (bad_ || (may_be_empty && value.empty())) return *this;
    if (auto ok = make_robot_id(value, what_ + " " + field); !ok)
      fail(value.size() > kMaxRobotIdLength ? reason::kTooLong : reason::kBadId, ok.error().message);
    return *this;
  }
  Check& text(const std::string& field, const std::string& value, std::size_t bound = kMaxTextLength) {
    if (!bad_ && value.size() > bound)
      fail(reason::kTooLong, what_ + ": " + field + " has " + std::to_string(value.size()) + " characters, at most " +
                                 std::to_string(bound) + " are allowed");
    return *this;
  }
  Check& finite(const std::string& field, double v) {
    if (!bad_ && !std::isfinite(v)) fail(reason::kNotFinite, what_ + ": " + field + " is " + number(v));
    return *this;
  }
  Check& range(const std::string& field, double v, double lo, double hi) {
    finite(field, v);
    if (!bad_ && (v < lo || v > hi))
      fail(reason::kOutOfRange, what_ + ": " + field + " = " + number(v) + ", expected [" + number(lo) + ", " +
                                    number(hi) + "]");
    return *this;
  }
  Check& pose(const std::string& field, const msg::Pose2D& p) {
    // A building is a few hundred metres at most: a pose past a kilometre is no pose.
    range(field + ".x", p.x(), -1e3, 1e3).range(field + ".y", p.y(), -1e3, 1e3).finite(field + ".theta", p.theta());
    return *this;
  }
  Check& count(const std::string& field, std::size_t n, std::size_t bound) {
    if (!bad_ && n > bound)
      fail(reason::kTooLong, what_ + ": " + field + " has " + std::to_string(n) + " entries, at most " +
                                 std::to_string(bound) + " are allowed");
    return *this;
  }
  Check& grid(const std::string& field, const msg::GridFrame& g) {
    if (!bad_ && (g.width() == 0 || g.height() == 0 || g.width() > kMaxMapCells || g.height() > kMaxMapCells))
      fail(reason::kOutOfRange, what_ + ": " + field + " is " + std::to_string(g.width()) + " x " +
                                    std::to_string(g.height()) + " cells, expected 1 to " +
                                    std::to_string(kMaxMapCells) + " a side");
    range(field + ".resolution", g.resolution(), 0.01, 1.0);
    range(field + ".origin.x", g.origin().x(), -1e4, 1e4).range(field + ".origin.y", g.origin().y(), -1e4, 1e4);
    return *this;
  }
  Check& that(bool ok, const char* why, const std::string& message) {
    if (!bad_ && !ok) fail(why, what_ + ": " + message);
    return *this;
  }
  Checked result() const { return bad_; }

 private:
  static std::string number(double v) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%g", v);
    return buf;
  }
  void fail(const char* why, std::string message) { bad_ = Rejection{why, std::move(message)}; }

  std::string what_;
  Checked bad_;
};

/// "topic from 'robot'": the claimed robot shown safely, since it is unchecked yet.
std::string from(const char* topic, const std::string& robot) { return std::string(topic) + " from '" + shown(robot) + "'"; }

Check& camera(Check& c, const msg::CameraIntrinsics& k) {
  c.range("intrinsics.width", k.width(), 1, 4096).range("intrinsics.height", k.height(), 1, 4096);
  c.range("intrinsics.fx", k.fx(), 1e-3, 1e6).range("intrinsics.fy", k.fy(), 1e-3, 1e6);
  c.range("intrinsics.cx", k.cx(), -1e5, 1e5).range("intrinsics.cy", k.cy(), -1e5, 1e5);
  c.range("intrinsics.max_range_m", k.max_range_m(), 0, 1e3).range("intrinsics.mount_height_m", k.mount_height_m(), -10, 10);
  return c;
}

bool known(msg::Action a) {
  return a == msg::ACTION_STOP || a == msg::ACTION_MOVE_FORWARD || a == msg::ACTION_TURN_LEFT ||
         a == msg::ACTION_TURN_RIGHT;
}

}  // namespace

std::string shown(const std::string& text) {
  std::string s = text.substr(0, 40);
  for (char& c : s)
    if (static_cast<unsigned char>(c) < 0x20 || static_cast<unsigned char>(c) >= 0x7f) c = '?';
  return text.size() > 40 ? s + "..." : s;
}

std::string sender_of(const eprosima::fastdds::dds::SampleInfo& info) {
  const Participant::Prefix p = Participant::prefix_of(info);
  char buf[2 * 12 + 1];
  for (std::size_t i = 0; i < p.size(); ++i) std::snprintf(buf + 2 * i, 3, "%02x", p[i]);
  return buf;
}

Checked check(const msg::DepthFrame& m) {
  Check c(from("sensor/depth", m.robot_id()) + " step " + std::to_string(m.step()));
  c.id("robot_id", m.robot_id()).pose("pose", m.pose());
  camera(c, m.intrinsics());
  const std::size_t expected = static_cast<std::size_t>(m.intrinsics().width()) * m.intrinsics().height();
  c.that(m.depth_mm().size() == expected, reason::kBadSize,
         std::to_string(m.depth_mm().size()) + " depth values for a " + std::to_string(m.intrinsics().width()) +
             " x " + std::to_string(m.intrinsics().height()) + " image");
  return c.result();
}

Checked check(const msg::RobotPose& m) {
  Check c(from("state/pose", m.robot_id()) + " step " + std::to_string(m.step()));
  return c.id("robot_id", m.robot_id()).pose("pose", m.pose()).result();
}

Checked check(const msg::SimTick& m) {
  Check c("sim/clock step " + std::to_string(m.step()));
  c.count("robots_alive", m.robots_alive().size(), kMaxFleetSize);
  for (std::size_t i = 0; i < m.robots_alive().size(); ++i) c.id("robots_alive[" + std::to_string(i) + "]", m.robots_alive()[i]);
  return c.result();
}

Checked check(const msg::EpisodeStatus& m) {
  Check c("sim/episode " + std::to_string(m.episode()));
  c.text("scene", m.scene()).text("reason", m.reason()).grid("map_frame", m.map_frame());
  c.range("scene_area_m2", m.scene_area_m2(), 0, 1e7).range("explored_m2", m.explored_m2(), 0, 1e7);
  return c.range("coverage_pct", m.coverage_pct(), 0, 100).result();
}

Checked check(const msg::ActionCommand& m) {
  Check c(from("control/actions for", m.robot_id()) + " step " + std::to_string(m.step()));
  c.id("robot_id", m.robot_id());
  return c.that(known(m.action()), reason::kBadEnum, "unknown action " + std::to_string(static_cast<std::uint32_t>(m.action())))
      .result();
}

Checked check(const msg::PlannerStatus& m) {
  Check c("plan/status step " + std::to_string(m.step()));
  return c.text("reason", m.reason()).range("plan_ms_total", m.plan_ms_total(), 0, 1e12).result();
}

Checked check(const msg::GoalAssignment& m) {
  Check c(from("plan/goals for", m.robot_id()));
  c.id("robot_id", m.robot_id()).text("planner", m.planner());
  if (m.has_goal()) c.range("goal.x", m.goal().x(), -1e3, 1e3).range("goal.y", m.goal().y(), -1e3, 1e3);
  return c.result();
}

Checked check(const msg::MapPatch& m) {
  Check c("map/updates version " + std::to_string(m.version()));
  c.text("encoding", m.encoding(), 32).range("tile_size", m.tile_size(), 1, 1024);
  c.count("tiles", m.tiles().size(), 1u << 16);
  const std::size_t cells = static_cast<std::size_t>(m.tile_size()) * m.tile_size();
  for (const auto& t : m.tiles())  // no run of a tile's encoding takes more than two bytes a cell
    c.that(t.data().size() <= 2 * cells + 16, reason::kTooLong,
           "tile (" + std::to_string(t.tile_x()) + ", " + std::to_string(t.tile_y()) + ") has " +
               std::to_string(t.data().size()) + " bytes for " + std::to_string(cells) + " cells");
  return c.result();
}

Checked check(const msg::MapSnapshot& m) {
  Check c("map/snapshot version " + std::to_string(m.version()));
  c.text("encoding", m.encoding(), 32).grid("frame", m.frame());
  const std::size_t cells = static_cast<std::size_t>(m.frame().width()) * m.frame().height();
  return c.that(m.data().size() <= 2 * cells + 16, reason::kTooLong,
                std::to_string(m.data().size()) + " bytes for " + std::to_string(cells) + " cells")
      .result();
}

Checked check(const msg::MapResyncRequest& m) {
  return Check("map/resync").text("requester", m.requester()).result();
}

Checked check(const msg::RobotInfo& m) {
  Check c(from("fleet/robots", m.robot_id()));
  c.id("robot_id", m.robot_id()).text("source", m.source(), 64);
  c.range("body.radius_m", m.body().radius_m(), 0, 10).range("body.height_m", m.body().height_m(), 0, 10);
  // The camera it announces is for information (frames carry their own): finite is enough.
  const auto& k = m.camera();
  c.finite("camera.fx", k.fx()).finite("camera.fy", k.fy()).finite("camera.cx", k.cx()).finite("camera.cy", k.cy());
  c.finite("camera.max_range_m", k.max_range_m()).finite("camera.mount_height_m", k.mount_height_m());
  return c.that(m.state() == msg::ROBOT_ACTIVE || m.state() == msg::ROBOT_STOPPED, reason::kBadEnum,
                "unknown state " + std::to_string(static_cast<std::uint32_t>(m.state())))
      .result();
}

Checked check(const msg::SpawnRequest& m) {
  Check c("fleet/spawn '" + shown(m.request_id()) + "'");
  c.text("request_id", m.request_id()).id("robot_id", m.robot_id(), true).id("near_robot_id", m.near_robot_id(), true);
  if (m.has_pose()) c.pose("pose", m.pose());
  return c.result();
}

Checked check(const msg::RemoveRequest& m) {
  Check c("fleet/remove '" + shown(m.request_id()) + "'");
  return c.text("request_id", m.request_id()).id("robot_id", m.robot_id()).result();
}

Checked check(const msg::FleetReply& m) {
  Check c("fleet/reply '" + shown(m.request_id()) + "'");
  return c.text("request_id", m.request_id()).text("error", m.error(), 4096).id("robot_id", m.robot_id(), true).result();
}

Checked check(const msg::ServiceHealth& m) {
  Check c("services/health '" + shown(m.service()) + "'");
  return c.text("service", m.service(), 128).text("kind", m.kind(), 64).text("state", m.state(), 64).text("detail", m.detail())
      .result();
}

Checked check(const msg::PolicyUpdate& m) {
  Check c("train/policy version " + std::to_string(m.version()));
  return c.text("architecture", m.architecture()).text("origin", m.origin())
      .that(m.version() > 0, reason::kOutOfRange, "version 0 is the model file's own; a published policy has 1 or more")
      .that(!m.model().empty(), reason::kBadSize, "the model is empty")
      .count("model", m.model().size(), kMaxPolicyBytes)
      .result();
}

Checked check(const msg::TrainingRound& m) {
  Check c("train/round " + std::to_string(m.round()));
  c.that(m.round() > 0, reason::kOutOfRange, "round 0; rounds count from 1")
      .text("config", m.config(), kMaxConfigText)
      .count("tasks", m.tasks().size(), kMaxRoundTasks);
  for (std::size_t k = 0; k < m.tasks().size(); ++k) {
    const auto& t = m.tasks()[k];
    const std::string task = "tasks[" + std::to_string(k) + "]";
    c.text(task + ".scene", t.scene()).text(task + ".worker_id", t.worker_id(), 128)
        .that(t.slot() == k, reason::kOutOfRange, task + " has slot " + std::to_string(t.slot()));
  }
  return c.result();
}

Checked check(const msg::ExperienceBatch& m) {
  Check c("train/experience from '" + shown(m.worker_id()) + "', round " + std::to_string(m.round()) + ", slot " +
          std::to_string(m.slot()));
  return c.text("worker_id", m.worker_id(), 128)
      .that(!m.payload().empty(), reason::kBadSize, "the payload is empty")
      .count("payload", m.payload().size(), kMaxExperienceBytes)
      .result();
}

Checked check(const msg::RolloutWorkerStatus& m) {
  Check c("train/workers '" + shown(m.worker_id()) + "'");
  return c.text("worker_id", m.worker_id(), 128).that(!m.worker_id().empty(), reason::kBadId, "an empty worker id")
      .text("state", m.state(), 64).result();
}

Checked check(const msg::TrainingStatus& m) {
  Check c("train/status of '" + shown(m.run()) + "'");
  c.text("run", m.run(), 4096).text("state", m.state(), 64).count("workers", m.workers().size(), kMaxRoundTasks);
  for (const auto& w : m.workers()) c.text("a worker id", w, 128);
  return c.finite("episode_return", m.episode_return()).finite("coverage_pct", m.coverage_pct())
      .finite("policy_loss", m.policy_loss()).finite("value_loss", m.value_loss()).finite("entropy", m.entropy())
      .finite("explained_variance", m.explained_variance()).result();
}

std::uint64_t Rejections::count(const std::string& reason) const {
  auto it = by_reason_.find(reason);
  return it == by_reason_.end() ? 0 : it->second;
}

void Rejections::reject(const Rejection& r, const std::string& sender) {
  ++count_;
  ++by_reason_[r.reason];
  // One line per sender and reason at once, then a count at most every 10 s:
  // a flood of bad samples must not flood the log. Past 256 senders and
  // reasons, the rest share one line per reason.
  auto key = std::make_pair(seen_.size() < 256 ? sender : std::string("others"), r.reason);
  const std::int64_t now = std::chrono::duration_cast<std::chrono::milliseconds>(
                               std::chrono::steady_clock::now().time_since_epoch())
                               .count();
  auto [it, first] = seen_.try_emplace(key);
  Seen& s = it->second;
  const std::string who = sender.empty() ? "" : " (from participant " + sender + ")";
  if (first) {
    spdlog::warn("rejected ({}): {}{}", r.reason, r.message, who);
    s.logged_ms = now;
    return;
  }
  ++s.since_log;
  if (now - s.logged_ms >= 10000) {
    spdlog::warn("rejected ({}): {} more in {:.0f} s{}, the last: {}", r.reason, s.since_log, (now - s.logged_ms) / 1e3,
                 who, r.message);
    s.since_log = 0;
    s.logged_ms = now;
  }
}

bool Authority::accepts(const eprosima::fastdds::dds::SampleInfo& info) {
  const Participant::Prefix sender = Participant::prefix_of(info);
  if (followed_ && *followed_ != sender && participant_.has_left(*followed_)) {
    spdlog::info("the {} this service followed left the domain; following participant {}", role_, sender_of(info));
    followed_.reset();
  }
  if (!followed_) followed_ = sender;
  return *followed_ == sender;
}

bool Authority::admit(const eprosima::fastdds::dds::SampleInfo& info, Rejections& rejected, const std::string& what) {
  if (accepts(info)) return true;
  rejected.reject(reason::kForeign, what + ": not from the " + role_ + " this service follows", sender_of(info));
  return false;
}

}  // namespace comap::dds
