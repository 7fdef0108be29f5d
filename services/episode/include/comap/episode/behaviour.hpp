#pragma once
// How a fleet moved during an episode, counted so that planners can be told
// apart by more than their steps (docs/results.md, "Where the steps go"):
// robots retracing each other's paths, a robot retracing its own, robots
// standing without anything to do, and goals dropped before they were
// reached. Counted on a coarse grid of the floor (0.5 m cells, wider than a
// robot), from the robots' poses and goals step by step.

#include <map>
#include <optional>

#include "comap/core/grid_map.hpp"
#include "comap/core/ids.hpp"
#include "comap/core/pose2.hpp"

namespace comap::episode {

struct Behaviour {
  long robot_steps{0};        ///< one per robot per step it was in the episode
  long idle_robot_steps{0};   ///< of those, with no goal or standing at its goal (within the goal radius)
  long cell_entries{0};       ///< coarse cells entered (a robot moving from one into another)
  long overlap_entries{0};    ///< of those, into a cell another robot had entered before
  long backtrack_entries{0};  ///< of those, into a cell this robot had entered before
  long goal_switches{0};      ///< a goal replaced or dropped before the robot reached it
  double path_m{0};           ///< distance driven, all robots

  /// Pooled with another episode's counts.
  Behaviour& operator+=(const Behaviour& o) {
    robot_steps += o.robot_steps, idle_robot_steps += o.idle_robot_steps, cell_entries += o.cell_entries;
    overlap_entries += o.overlap_entries, backtrack_entries += o.backtrack_entries, goal_switches += o.goal_switches;
    path_m += o.path_m;
    return *this;
  }

  double idle_pct() const { return robot_steps ? 100.0 * idle_robot_steps / robot_steps : 0.0; }
  double overlap_pct() const { return cell_entries ? 100.0 * overlap_entries / cell_entries : 0.0; }
  double backtrack_pct() const { return cell_entries ? 100.0 * backtrack_entries / cell_entries : 0.0; }
  /// Goal switches per robot per 100 steps.
  double switches_per_100_steps() const { return robot_steps ? 100.0 * goal_switches / robot_steps : 0.0; }
};

class BehaviourMeter {
 public:
  /// `floor`: the scene's grid (its extent is what is covered).
  explicit BehaviourMeter(const GridGeometry& floor, double cell_m = 0.5, double goal_radius_m = 0.25);

  /// One step of one robot: where it was and where it is after the step, and
  /// the goal it followed during the step. Its first call places it.
  void add(const RobotId& id, Point2 from, Point2 to, const std::optional<Point2>& goal);

  const Behaviour& behaviour() const { return counts_; }

 private:
  struct Robot {
    GridMap<std::uint8_t> entered;
    std::optional<Point2> goal;  ///< the goal of its last step
  };
  Cell cell_of(Point2 p) const;

  GridGeometry grid_;
  double goal_radius_m_;
  GridMap<std::uint16_t> robots_entered_;  ///< how many robots have entered each cell
  std::map<RobotId, Robot> robots_;
  Behaviour counts_;
};

}  // namespace comap::episode
