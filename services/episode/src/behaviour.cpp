#include "comap/episode/behaviour.hpp"

#include <algorithm>
#include <cmath>

namespace comap::episode {

BehaviourMeter::BehaviourMeter(const GridGeometry& floor, double cell_m, double goal_radius_m)
    : goal_radius_m_(goal_radius_m) {
  floor.check();
  grid_.resolution = cell_m;
  grid_.origin = floor.origin;
  grid_.width = std::max(1, static_cast<int>(std::ceil(floor.width_m() / cell_m)));
  grid_.height = std::max(1, static_cast<int>(std::ceil(floor.height_m() / cell_m)));
  robots_entered_ = GridMap<std::uint16_t>(grid_);
}

Cell BehaviourMeter::cell_of(Point2 p) const {
  const Cell c = grid_.world_to_cell(p);
  return {std::clamp(c.x, 0, grid_.width - 1), std::clamp(c.y, 0, grid_.height - 1)};
}

void BehaviourMeter::add(const RobotId& id, Point2 from, Point2 to, const std::optional<Point2>& goal) {
  auto [it, placed] = robots_.try_emplace(id);
  Robot& r = it->second;
  if (placed) {
    r.entered = GridMap<std::uint8_t>(grid_);
    const Cell start = cell_of(from);
    r.entered[start] = 1;
    ++robots_entered_[start];
  }
  ++counts_.robot_steps;
  if (!goal || (to - *goal).norm() <= goal_radius_m_) ++counts_.idle_robot_steps;
  // The goal changes at the start of a step, from where the robot stood then.
  const bool had_reached = r.goal && (from - *r.goal).norm() <= goal_radius_m_;
  if (r.goal && !had_reached && (!goal || !(*goal == *r.goal))) ++counts_.goal_switches;
  r.goal = goal;
  counts_.path_m += (to - from).norm();

  const Cell a = cell_of(from), b = cell_of(to);
  if (a == b) return;
  ++counts_.cell_entries;
  const bool own = r.entered[b] != 0;
  counts_.backtrack_entries += own;
  counts_.overlap_entries += robots_entered_[b] > (own ? 1 : 0);
  if (!own) {
    r.entered[b] = 1;
    ++robots_entered_[b];
  }
}

}  // namespace comap::episode
