#include "view.hpp"

#include <nlohmann/json.hpp>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <deque>
#include <map>
#include <mutex>
#include <optional>
#include <random>
#include <thread>

#include "comap/core/result.hpp"
#include "comap/core/ids.hpp"
#include "comap/dds/convert.hpp"
#include "comap/dds/inbound.hpp"
#include "comap/dds/map_replica.hpp"
#include "comap/dds/node.hpp"
#include "comap/dds/participant.hpp"
#include "comap/dds/roster.hpp"
#include "comap/dds/topics.hpp"
#include "comap/mapping/frontiers.hpp"
#include "comap/msg/fleetPubSubTypes.h"
#include "comap/msg/healthPubSubTypes.h"
#include "comap/msg/planPubSubTypes.h"
#include "comap/msg/sensorPubSubTypes.h"
#include "comap/msg/simPubSubTypes.h"
#include "comap/view/channels.hpp"
#include "comap/view/page.hpp"
#include "comap/view/server.hpp"

namespace comap::cli {

namespace {

namespace t = dds::topics;
using Clock = std::chrono::steady_clock;
using nlohmann::json;

constexpr double kPathSpacingM = 0.1;

bool is_loopback(const std::string& bind) { return bind == "::1" || bind.rfind("127.", 0) == 0; }

std::string make_token() {
  std::random_device device;
  char buf[33];
  for (int i = 0; i < 4; ++i) std::snprintf(buf + 8 * i, 9, "%08x", device());
  return buf;
}

/// A client's robot request, checked, waiting for the DDS loop to send it.
struct FleetRequest {
  bool add{true};
  msg::SpawnRequest spawn;
  msg::RemoveRequest remove;
};

/// The checks `comap robot add/remove` makes, on a client's JSON.
Result<FleetRequest> parse_request(const view::ClientMessage& m) {
  auto bad = [&](const std::string& why) {
    return Result<FleetRequest>(Error{ErrorCode::kInvalidArgument, m.topic + ": " + why});
  };
  const json j = json::parse(m.payload, nullptr, /*allow_exceptions=*/false);
  if (j.is_discarded() || !j.is_object()) return bad("the message must be a JSON object");
  auto id_field = [&](const char* name) -> Result<std::string> {
    if (!j.contains(name)) return std::string();
    if (!j.at(name).is_string()) return Error{ErrorCode::kInvalidArgument, std::string(name) + " must be a string"};
    const std::string id = j.at(name).get<std::string>();
    if (auto ok = make_robot_id(id, name); !ok) return ok.error();
    return id;
  };
  FleetRequest r;
  if (m.topic == view::kRemoveRobotTopic) {
    auto id = id_field("id");
    if (!id) return bad(id.error().message);
    if (id->empty()) return bad("give the robot's \"id\"");
    r.add = false;
    r.remove.robot_id(*id);
    return r;
  }
  auto id = id_field("id");
  auto near = id_field("near");
  if (!id) return bad(id.error().message);
  if (!near) return bad(near.error().message);
  r.spawn.robot_id(*id);
  r.spawn.near_robot_id(*near);
  const bool has_x = j.contains("x"), has_y = j.contains("y");
  if (has_x || has_y) {
    auto number = [&](const char* name) -> std::optional<double> {
      if (!j.contains(name) || !j.at(name).is_number()) return std::nullopt;
      const double v = j.at(name).get<double>();
      return std::isfinite(v) ? std::optional<double>(v) : std::nullopt;
    };
    const auto x = number("x"), y = number("y");
    const auto theta = j.contains("theta") ? number("theta") : std::optional<double>(0.0);
    if (!x || !y || !theta) return bad("a pose takes finite numbers x, y (and theta)");
    r.spawn.has_pose(true);
    r.spawn.pose(dds::to_msg(Pose2(*x, *y, *theta)));
  }
  return r;
}

/// Everything the view shows, as the services last published it.
class FleetState {
 public:
  explicit FleetState(dds::Participant& p)
      : participant_(p),
        episode_r_(p, t::kEpisode, t::state_stream()),
        pose_r_(p, t::kPose, t::poses(/*realtime=*/true)),  // best effort: matches either mode's writer
        goals_r_(p, t::kGoals, t::in(t::state_stream(), t::kEveryRobot)),
        planner_r_(p, t::kPlannerStatus, t::steps()),
        health_r_(p, t::kHealth, t::presence()),
        roster_(p),
        sim_(p, "simulator"),
        planner_(p, "planner") {}

  void poll() {
    auto from = [&](dds::Authority& a, const auto& s) { return a.admit(s->info, rejected_, "view"); };
    while (auto s = dds::take_checked_sample(episode_r_, rejected_)) {
      if (!from(sim_, s)) continue;
      const msg::EpisodeStatus& e = *s->data;
      if (!episode_ || episode_->episode() != e.episode() || !map_) start_episode(e);
      episode_ = e;
      if (coverage_.empty() || coverage_.back().first < static_cast<int>(e.step()))
        coverage_.emplace_back(static_cast<int>(e.step()), e.coverage_pct());
    }
    while (auto s = dds::take_checked_sample(pose_r_, rejected_)) {
      if (!from(sim_, s) || (episode_ && s->data->episode() != episode_->episode())) continue;
      auto pose = dds::from_msg(s->data->pose(), "state/pose");
      if (!pose) continue;
      step_ = std::max(step_, static_cast<int>(s->data->step()));
      const std::string& id = s->data->robot_id();
      poses_[id] = *pose;
      view::thin_append(paths_[id], pose->translation(), kPathSpacingM);
    }
    while (auto s = dds::take_checked_sample(goals_r_, rejected_)) {
      if (!from(planner_, s)) continue;
      if (s->data->has_goal()) goals_[s->data->robot_id()] = Point2{s->data->goal().x(), s->data->goal().y()};
      else goals_.erase(s->data->robot_id());
    }
    while (auto s = dds::take_checked_sample(planner_r_, rejected_))
      if (from(planner_, s)) policy_version_ = s->data->policy_version();
    while (auto s = health_r_.take_sample()) {
      if (s->data) services_[s->data->service()] = *s->data;
      else
        for (auto it = services_.begin(); it != services_.end();)
          it = it->second.state() == "stopped" ? services_.erase(it) : std::next(it);
    }
    roster_.poll(&rejected_);
    for (const auto& [id, info] : roster_.alive())
      if (!colours_.count(id.str())) colours_.emplace(id.str(), static_cast<int>(colours_.size()));
    if (map_) {
      map_->poll(rejected_);
      if (map_->replica().version() != map_version_seen_) {  // the time a map message says is this one
        map_version_seen_ = map_->replica().version();
        map_version_at_ns_ = view::wall_clock_ns();
      }
    }
  }

  std::string robots() const {
    std::vector<view::RobotState> out;
    for (const auto& [id, info] : roster_.alive()) {
      const auto pose = poses_.find(id.str());
      if (pose == poses_.end()) continue;  // announced, no pose yet
      const auto goal = goals_.find(id.str());
      out.push_back({id.str(), pose->second, goal == goals_.end() ? std::nullopt : std::optional<Point2>(goal->second),
                     info.source(), colours_.at(id.str())});
    }
    return view::robots_message(step_, out);
  }

  std::string trajectories() const {
    std::vector<view::RobotPath> out;
    for (const auto& [id, info] : roster_.alive())
      if (auto p = paths_.find(id.str()); p != paths_.end()) out.push_back({id.str(), p->second});
    return view::trajectories_message(out);
  }

  std::optional<std::string> episode() const {
    if (!episode_) return std::nullopt;
    view::EpisodeState e;
    e.episode = episode_->episode();
    e.scene = episode_->scene();
    e.step = static_cast<int>(episode_->step());
    e.max_steps = static_cast<int>(episode_->max_steps());
    e.coverage_pct = episode_->coverage_pct();
    e.explored_m2 = episode_->explored_m2();
    e.scene_area_m2 = episode_->scene_area_m2();
    e.done = episode_->done();
    e.reason = episode_->reason();
    e.coverage = view::thin_curve(coverage_, view::kCurvePoints);
    return view::episode_message(e);
  }

  std::string services() const {
    std::vector<view::ServiceState> out;
    for (const auto& [name, h] : services_)
      out.push_back({name, h.kind(), h.state(), h.detail(), h.pid(), h.step(), h.restarts(),
                     static_cast<std::uint32_t>(h.rejected())});
    return view::services_message(out, policy_version_);
  }

  /// What the map channels say now, if the map changed since the last call:
  /// the whole map when it is due (`whole`, or a new episode), else the
  /// tiles changed since the last whole one; the box changed since then, for
  /// clients that keep only a topic's latest message; the frontier nodes.
  struct MapMessages {
    std::optional<std::string> whole, tiles;
    std::string recent, frontiers;
  };
  std::optional<MapMessages> map_if_new(bool whole) {
    if (!map_ || map_->replica().version() == 0 || map_->replica().version() == map_version_sent_) return std::nullopt;
    map_version_sent_ = map_->replica().version();
    const OccupancyMap& map = map_->replica().map();
    MapMessages out;
    view::MapStamp stamp{map_version_at_ns_, map_id_, map_version_sent_};
    if (whole || !base_ || base_->geometry() != map.geometry()) {
      base_ = map;
      stamp.map_id = ++map_id_;
      out.whole = view::map_message(map, stamp);
    } else {
      out.tiles = view::map_tiles_message(*base_, map, stamp);
    }
    out.recent = view::map_recent_message(*base_, map, stamp);
    std::vector<Point2> nodes;
    for (const auto& n : mapping::extract_frontiers(map).nodes) nodes.push_back(n.position);
    out.frontiers = view::frontiers_message(nodes);
    return out;
  }

 private:
  void start_episode(const msg::EpisodeStatus& e) {
    auto g = dds::from_msg(e.map_frame(), "sim/episode");
    if (!g) return;
    map_.reset();
    map_.emplace(participant_, "view", *g, e.episode());
    map_version_sent_ = map_version_seen_ = 0;
    base_.reset();  // the next map message is whole
    coverage_.clear();
    paths_.clear();
    goals_.clear();
    step_ = 0;
  }

  dds::Participant& participant_;
  dds::Reader<msg::EpisodeStatusPubSubType> episode_r_;
  dds::Reader<msg::RobotPosePubSubType> pose_r_;
  dds::Reader<msg::GoalAssignmentPubSubType> goals_r_;
  dds::Reader<msg::PlannerStatusPubSubType> planner_r_;
  dds::Reader<msg::ServiceHealthPubSubType> health_r_;
  dds::FleetRoster roster_;
  dds::Authority sim_, planner_;
  dds::Rejections rejected_;
  std::optional<dds::MapFollower> map_;
  std::uint32_t map_version_sent_{0}, map_version_seen_{0};
  std::uint64_t map_version_at_ns_{0};  // wall clock: when this view took map_version_seen_ from DDS
  std::optional<OccupancyMap> base_;  // the map of the last whole map message
  std::uint32_t map_id_{0};
  std::optional<msg::EpisodeStatus> episode_;
  std::vector<std::pair<int, double>> coverage_;
  std::map<std::string, Pose2> poses_;
  std::map<std::string, std::vector<Point2>> paths_;
  std::map<std::string, Point2> goals_;
  std::map<std::string, int> colours_;  // by the order robots joined, as the PNGs' legend
  std::map<std::string, msg::ServiceHealth> services_;
  std::uint32_t policy_version_{0};
  int step_{0};
};

}  // namespace

int run_view(const ViewOptions& o) {
  dds::install_stop_handlers();
  dds::Participant participant(o.domain, "comap-view", o.profile);
  FleetState fleet(participant);
  dds::Writer<msg::SpawnRequestPubSubType> spawn_w(participant, t::kSpawn, t::stream());
  dds::Writer<msg::RemoveRequestPubSubType> remove_w(participant, t::kRemove, t::stream());
  dds::Reader<msg::FleetReplyPubSubType> replies(participant, t::kFleetReply, t::stream());

  // Requests come on the server's thread; the DDS loop below sends them.
  std::mutex mutex;
  std::deque<FleetRequest> requests;
  constexpr std::size_t kMaxWaiting = 16;
  auto on_message = [&](const view::ClientMessage& m) -> std::optional<std::string> {
    auto r = parse_request(m);
    if (!r) return r.error().message;
    std::lock_guard lock(mutex);
    if (requests.size() >= kMaxWaiting) return m.topic + ": refused, " + std::to_string(kMaxWaiting) + " requests are waiting";
    requests.push_back(std::move(*r));
    return std::nullopt;
  };

  view::ServerOptions so;
  so.bind = o.bind;
  so.port = o.port;
  so.page = std::string(view::page_html());
  so.token = o.token;
  if (!is_loopback(o.bind) && so.token.empty()) so.token = make_token();
  view::Server server(so, view::view_channels(), {view::kAddRobotTopic, view::kRemoveRobotTopic}, on_message);
  const std::string host = (o.bind == "0.0.0.0" ? "HOST" : o.bind) + ":" + std::to_string(server.port());
  std::printf("comap view: http://%s/ on DDS domain %u\n", host.c_str(), o.domain);
  std::printf("  Foxglove Studio: open a Foxglove WebSocket connection to ws://%s\n", host.c_str());
  if (!so.token.empty())
    std::printf("  anyone who reaches it may watch; adding or removing robots needs http://%s/?token=%s\n", host.c_str(),
                so.token.c_str());
  std::printf("Ctrl-C stops it\n");
  std::fflush(stdout);

  std::map<std::string, std::string> ours;  // request id -> "add" or "remove"
  int sent = 0;
  const auto period = std::chrono::duration<double>(1.0 / o.rate_hz);
  auto next_fast = Clock::now(), next_slow = Clock::now(), next_whole = Clock::now();
  while (!dds::stop_requested()) {
    fleet.poll();
    std::deque<FleetRequest> now;
    {
      std::lock_guard lock(mutex);
      now.swap(requests);
    }
    for (FleetRequest& r : now) {
      const std::string id = "view-" + std::to_string(::getpid()) + "-" + std::to_string(++sent);
      ours[id] = r.add ? "add" : "remove";
      if (r.add) {
        r.spawn.request_id(id);
        spawn_w.write(r.spawn);
      } else {
        r.remove.request_id(id);
        remove_w.write(r.remove);
      }
    }
    while (auto reply = replies.take())
      if (auto it = ours.find(reply->request_id()); it != ours.end()) {
        server.publish(view::kFleetReplyChannel,
                       view::fleet_reply_message(it->second, reply->ok(), reply->robot_id(), reply->error()));
        ours.erase(it);
      }
    const auto t = Clock::now();
    if (t >= next_fast) {
      next_fast = t + std::chrono::duration_cast<Clock::duration>(period);
      server.publish(view::kRobotsChannel, fleet.robots());
      if (auto e = fleet.episode()) server.publish(view::kEpisodeChannel, *e);
    }
    if (t >= next_slow) {
      next_slow = t + std::chrono::seconds(1);
      // The whole map every 5 s (late clients need no more), what changed
      // since then every second.
      const bool whole = t >= next_whole;
      if (auto m = fleet.map_if_new(whole)) {
        if (m->whole) {
          server.publish(view::kMapChannel, std::move(*m->whole));
          next_whole = t + std::chrono::seconds(5);
        }
        if (m->tiles) server.publish(view::kMapTilesChannel, std::move(*m->tiles));
        server.publish(view::kMapRecentChannel, std::move(m->recent));
        server.publish(view::kFrontiersChannel, std::move(m->frontiers));
      }
      server.publish(view::kTrajectoriesChannel, fleet.trajectories());
      server.publish(view::kServicesChannel, fleet.services());
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  std::printf("comap view: stopped\n");
  return 0;
}

}  // namespace comap::cli
