#include "comap/sim/scene_generator.hpp"

#include <algorithm>
#include <cmath>

#include "comap/core/result.hpp"
#include "comap/core/rng.hpp"
#include "comap/sim/scene_analysis.hpp"

namespace comap::sim {

const std::vector<ScenePreset>& scene_presets() {
  static const std::vector<ScenePreset> presets{
      {"gibson-small", 15.0, 35.0, 9.0, false},    {"gibson-middle", 35.0, 70.0, 12.0, false},
      {"gibson-large", 70.0, 160.0, 14.0, false},  {"mp3d-small", 40.0, 100.0, 14.0, false},
      {"mp3d-middle", 100.0, 300.0, 18.0, true},   {"mp3d-large", 300.0, 1000.0, 22.0, true},
  };
  return presets;
}

std::vector<std::string> scene_preset_names() {
  std::vector<std::string> names;
  for (const auto& p : scene_presets()) names.push_back(p.name);
  return names;
}

const ScenePreset& find_scene_preset(const std::string& name) {
  std::string names;
  for (const auto& p : scene_presets()) {
    if (p.name == name) return p;
    names += (names.empty() ? "" : ", ") + p.name;
  }
  throw Exception(ErrorCode::kNotFound, "unknown scene preset '" + name + "' (valid: " + names + ")");
}

namespace {

// The generator works in whole cells of the map resolution, in building
// coordinates: the building covers cells [0, W) x [0, H), its outer walls are
// the first and last row and column, and walls are one cell thick.
constexpr int kMinRoomSide = 18;   // cells: rooms are at least 1.8 m wide
constexpr int kDoorMargin = 3;     // cells kept between a door and a wall junction
constexpr int kCorridorMin = 12;   // corridor width in cells
constexpr int kCorridorMax = 17;
constexpr double kDoorHeight = 2.0;

struct Rect {
  int x0, y0, x1, y1;  // interior cells [x0, x1) x [y0, y1)
  int w() const { return x1 - x0; }
  int h() const { return y1 - y0; }
};

struct Wall {
  bool vertical;  // along a column `line` (x = line), else along a row (y = line)
  int line;
  int lo, hi;     // span along the wall, cells [lo, hi)
  double height;
  std::vector<std::pair<int, int>> doors;  // spans [lo, hi) left open
};

/// A rectangle in metres (building coordinates) furniture must keep clear of.
struct Area {
  double x0, y0, x1, y1;
  bool overlaps(const Area& o, double gap) const {
    return x0 < o.x1 + gap && o.x0 < x1 + gap && y0 < o.y1 + gap && o.y0 < y1 + gap;
  }
};

struct Item {
  std::vector<Box> parts;  // building coordinates
  Area footprint;
};

class Builder {
 public:
  Builder(const ScenePreset& preset, Rng rng, double res, int width, int height)
      : p_(preset), rng_(rng), res_(res), W_(width), H_(height) {}

  std::vector<Box> build() {
    const double ext_h = rng_.uniform(2.6, 3.0);
    walls_.push_back({false, 0, 0, W_, ext_h, {}});
    walls_.push_back({false, H_ - 1, 0, W_, ext_h, {}});
    walls_.push_back({true, 0, 1, H_ - 1, ext_h, {}});
    walls_.push_back({true, W_ - 1, 1, H_ - 1, ext_h, {}});
    split({1, 1, W_ - 1, H_ - 1}, true);

    std::vector<Item> items;
    const std::vector<Area> zones = door_zones();
    for (const Rect& room : rooms_) furnish(room, zones, items);
    std::vector<Box> boxes = wall_boxes();
    const std::size_t n_walls = boxes.size();
    for (const auto& it : items) boxes.insert(boxes.end(), it.parts.begin(), it.parts.end());
    // Furniture must never cut a door off from the rest of the building.
    while (!items.empty() && !doors_connected(boxes)) {
      items.pop_back();
      boxes.resize(n_walls);
      for (const auto& it : items) boxes.insert(boxes.end(), it.parts.begin(), it.parts.end());
    }
    return boxes;
  }

  void set_ground_truth_inputs(const RobotConfig& robot, const GridGeometry& grid, int margin) {
    robot_ = robot;
    grid_ = grid;
    margin_ = margin;
  }

 private:
  // ---- rooms ---------------------------------------------------------------
  void split(const Rect& r, bool first) {
    const double area = r.w() * r.h() * res_ * res_;
    const bool can_v = r.w() >= 2 * kMinRoomSide + 1, can_h = r.h() >= 2 * kMinRoomSide + 1;
    if (area <= p_.max_room_area_m2 * rng_.uniform(0.7, 1.3) || (!can_v && !can_h)) {
      rooms_.push_back(r);
      return;
    }
    bool vertical = r.w() > r.h();
    if (std::abs(r.w() - r.h()) < 0.2 * std::max(r.w(), r.h())) vertical = rng_.bernoulli(0.5);
    if (vertical && !can_v) vertical = false;
    if (!vertical && !can_h) vertical = true;

    const int len = vertical ? r.w() : r.h();
    const int corridor = (first && p_.corridor && len >= 2 * kMinRoomSide + kCorridorMax + 2)
                             ? static_cast<int>(rng_.uniform_int(kCorridorMin, kCorridorMax))
                             : 0;
    const int lo = (vertical ? r.x0 : r.y0) + kMinRoomSide;
    const int hi = (vertical ? r.x1 : r.y1) - kMinRoomSide - 1 - (corridor ? corridor + 1 : 0);
    for (int attempt = 0; attempt < 24 && lo <= hi; ++attempt) {
      const int s = static_cast<int>(rng_.uniform_int(lo, hi));
      const int s2 = corridor ? s + corridor + 1 : s;
      if (blocks_door(r, vertical, s) || blocks_door(r, vertical, s2)) continue;
      add_wall(r, vertical, s, corridor > 0);
      if (corridor) {
        add_wall(r, vertical, s2, true);
      }
      if (vertical) {
        split({r.x0, r.y0, s, r.y1}, false);
        split({s2 + 1, r.y0, r.x1, r.y1}, false);
      } else {
        split({r.x0, r.y0, r.x1, s}, false);
        split({r.x0, s2 + 1, r.x1, r.y1}, false);
      }
      return;
    }
    rooms_.push_back(r);  // no split position clear of doors: keep the room whole
  }

  /// Would a wall at `s` across r meet one of r's boundary walls inside a door?
  bool blocks_door(const Rect& r, bool vertical, int s) const {
    for (const Wall& w : walls_) {
      if (w.vertical == vertical) continue;
      const bool boundary = vertical ? (w.line == r.y0 - 1 || w.line == r.y1) : (w.line == r.x0 - 1 || w.line == r.x1);
      if (!boundary) continue;
      for (const auto& [d0, d1] : w.doors)
        if (s + 1 + kDoorMargin > d0 && s - kDoorMargin < d1) return true;
    }
    return false;
  }

  void add_wall(const Rect& r, bool vertical, int s, bool corridor_wall) {
    Wall w{vertical, s, vertical ? r.y0 : r.x0, vertical ? r.y1 : r.x1, rng_.uniform(2.2, 3.0), {}};
    const int span = w.hi - w.lo;
    // One door per wall; corridor walls get one per ~5 m so rooms open onto them.
    const int n_doors = corridor_wall ? std::max(1, static_cast<int>(span * res_ / 5.0)) : 1;
    const int slot = span / n_doors;
    for (int k = 0; k < n_doors; ++k) {
      const int width = static_cast<int>(rng_.uniform_int(8, 10));
      const int a = w.lo + k * slot + kDoorMargin, b = w.lo + (k + 1) * slot - kDoorMargin - width;
      if (b < a) continue;
      const int d0 = static_cast<int>(rng_.uniform_int(a, b));
      w.doors.push_back({d0, d0 + width});
    }
    walls_.push_back(w);
  }

  std::vector<Box> wall_boxes() const {
    std::vector<Box> boxes;
    auto cells = [&](bool vertical, int line, int lo, int hi, double z0, double z1) {
      if (hi <= lo) return;
      if (vertical)
        boxes.push_back(to_world({line * res_, lo * res_, z0, (line + 1) * res_, hi * res_, z1}));
      else
        boxes.push_back(to_world({lo * res_, line * res_, z0, hi * res_, (line + 1) * res_, z1}));
    };
    for (const Wall& w : walls_) {
      int at = w.lo;
      auto doors = w.doors;
      std::sort(doors.begin(), doors.end());
      for (const auto& [d0, d1] : doors) {
        cells(w.vertical, w.line, at, d0, 0.0, w.height);
        cells(w.vertical, w.line, d0, d1, kDoorHeight, w.height);  // lintel
        at = d1;
      }
      cells(w.vertical, w.line, at, w.hi, 0.0, w.height);
    }
    return boxes;
  }

  // ---- furniture ------------------------------------------------------------
  /// Door openings widened into both rooms: nothing is placed there.
  std::vector<Area> door_zones() const {
    std::vector<Area> zones;
    const double reach = 0.8;
    for (const Wall& w : walls_)
      for (const auto& [d0, d1] : w.doors) {
        if (w.vertical)
          zones.push_back({w.line * res_ - reach, d0 * res_ - 0.1, (w.line + 1) * res_ + reach, d1 * res_ + 0.1});
        else
          zones.push_back({d0 * res_ - 0.1, w.line * res_ - reach, d1 * res_ + 0.1, (w.line + 1) * res_ + reach});
      }
    return zones;
  }

  void furnish(const Rect& room, const std::vector<Area>& zones, std::vector<Item>& items) {
    const Area inner{room.x0 * res_, room.y0 * res_, room.x1 * res_, room.y1 * res_};
    const double area = (inner.x1 - inner.x0) * (inner.y1 - inner.y0);
    const int wanted = static_cast<int>(rng_.uniform_int(1, std::max(1, static_cast<int>(area / 4.0))));
    for (int n = 0, attempts = 0; n < wanted && attempts < 40; ++attempts) {
      Item item = random_item(inner);
      if (item.parts.empty()) continue;
      bool clear = true;
      for (const Area& z : zones) clear = clear && !item.footprint.overlaps(z, 0.0);
      for (const Item& other : items) clear = clear && !item.footprint.overlaps(other.footprint, 0.1);
      if (!clear) continue;
      items.push_back(std::move(item));
      ++n;
    }
  }

  Item random_item(const Area& room) {
    const double roll = rng_.uniform();
    const double rw = room.x1 - room.x0, rh = room.y1 - room.y0;
    auto box_item = [&](Area f, double z0, double z1) {
      return Item{{to_world({f.x0, f.y0, z0, f.x1, f.y1, z1})}, f};
    };
    if (roll < 0.55) {
      // Against a wall: shelf (tall, shallow), cabinet (waist high) or bed/sofa (low, deep).
      double depth, length, height;
      if (roll < 0.25) depth = rng_.uniform(0.3, 0.4), length = rng_.uniform(0.8, 2.0), height = rng_.uniform(1.6, 2.2);
      else if (roll < 0.42) depth = rng_.uniform(0.4, 0.6), length = rng_.uniform(0.6, 1.4), height = rng_.uniform(0.6, 1.0);
      else depth = rng_.uniform(0.8, 1.6), length = rng_.uniform(1.6, 2.0), height = rng_.uniform(0.4, 0.55);
      const int side = static_cast<int>(rng_.uniform_int(0, 3));
      const bool along_x = side < 2;
      const double span = along_x ? rw : rh;
      if (length > span - 0.2 || depth > (along_x ? rh : rw) * 0.45) return {};
      const double a = rng_.uniform(0.0, span - length);
      Area f;
      if (side == 0) f = {room.x0 + a, room.y0, room.x0 + a + length, room.y0 + depth};
      else if (side == 1) f = {room.x0 + a, room.y1 - depth, room.x0 + a + length, room.y1};
      else if (side == 2) f = {room.x0, room.y0 + a, room.x0 + depth, room.y0 + a + length};
      else f = {room.x1 - depth, room.y0 + a, room.x1, room.y0 + a + length};
      return box_item(f, 0.0, height);
    }
    if (roll < 0.85) {
      // A table: a top 0.70-0.76 m up that overhangs four legs. A robot
      // (0.5 m tall) passes under the top but not through the legs.
      const double tw = rng_.uniform(0.8, 1.6), td = rng_.uniform(0.6, 1.0);
      if (tw > rw - 1.0 || td > rh - 1.0) return {};
      const double x0 = room.x0 + rng_.uniform(0.5, rw - tw - 0.5), y0 = room.y0 + rng_.uniform(0.5, rh - td - 0.5);
      const double top = rng_.uniform(0.70, 0.76), inset = 0.06, leg = 0.05;
      Item t;
      t.footprint = {x0, y0, x0 + tw, y0 + td};
      t.parts.push_back(to_world({x0, y0, top, x0 + tw, y0 + td, top + 0.04}));
      for (int k = 0; k < 4; ++k) {
        const double lx = (k & 1) ? x0 + tw - inset - leg : x0 + inset, ly = (k & 2) ? y0 + td - inset - leg : y0 + inset;
        t.parts.push_back(to_world({lx, ly, 0.0, lx + leg, ly + leg, top}));
      }
      return t;
    }
    // A chair or a stool in the open.
    const double s = rng_.uniform(0.4, 0.5);
    if (rw < s + 1.0 || rh < s + 1.0) return {};
    const double x0 = room.x0 + rng_.uniform(0.5, rw - s - 0.5), y0 = room.y0 + rng_.uniform(0.5, rh - s - 0.5);
    return box_item({x0, y0, x0 + s, y0 + s}, 0.0, rng_.uniform(0.45, 0.9));
  }

  /// True when the cells in front of every door, on both sides, lie in one body-free region.
  bool doors_connected(const std::vector<Box>& boxes) const {
    const auto blocked = rasterize(boxes, grid_, 0.0, robot_.height_m);
    const auto region = largest_component(body_free_centres(blocked, robot_.radius_m));
    for (const Wall& w : walls_)
      for (const auto& [d0, d1] : w.doors) {
        const int mid = (d0 + d1) / 2;
        for (int side : {-4, 4}) {
          const Cell c = w.vertical ? Cell{w.line + side + margin_, mid + margin_} : Cell{mid + margin_, w.line + side + margin_};
          if (!region[c]) return false;
        }
      }
    return true;
  }

  Box to_world(Box b) const {
    const double ox = -(W_ / 2) * res_, oy = -(H_ / 2) * res_;
    b.min_x += ox, b.max_x += ox, b.min_y += oy, b.max_y += oy;
    return b;
  }

  const ScenePreset& p_;
  Rng rng_;
  double res_;
  int W_, H_;
  RobotConfig robot_;
  GridGeometry grid_;
  int margin_{0};
  std::vector<Wall> walls_;
  std::vector<Rect> rooms_;
};

}  // namespace

Scene generate_scene(const std::string& preset_name, std::uint64_t seed, const RobotConfig& robot,
                     const MappingConfig& mapping, double res) {
  const ScenePreset& preset = find_scene_preset(preset_name);
  const Rng root(seed);
  Rng pick = root.fork(0);
  const double band = preset.max_area_m2 - preset.min_area_m2;
  const double target = pick.uniform(preset.min_area_m2 + 0.08 * band, preset.max_area_m2 - 0.08 * band);
  const double aspect = pick.uniform(1.0, 1.8);
  double footprint = target / 0.7;  // first guess; corrected from the measured area below
  constexpr int kMargin = 5;        // empty cells around the building
  const int max_side = static_cast<int>(46.0 / res);

  for (int attempt = 0; attempt < 16; ++attempt) {
    const int W = std::clamp(static_cast<int>(std::round(std::sqrt(footprint * aspect) / res)), kMinRoomSide + 2, max_side);
    const int H = std::clamp(static_cast<int>(std::round(footprint / (W * res) / res)), kMinRoomSide + 2, max_side);
    Scene scene;
    scene.name = preset_name + ":" + std::to_string(seed);
    scene.grid = GridGeometry{W + 2 * kMargin, H + 2 * kMargin, res,
                              {-(W / 2 + kMargin) * res, -(H / 2 + kMargin) * res}};
    Builder builder(preset, root.fork(1 + attempt), res, W, H);
    builder.set_ground_truth_inputs(robot, scene.grid, kMargin);
    scene.boxes = builder.build();
    compute_ground_truth(scene, robot, mapping);
    const double area = scene.explorable_area_m2;
    if (area >= preset.min_area_m2 && area < preset.max_area_m2) return scene;
    footprint *= std::clamp(target / std::max(area, 1.0), 0.5, 2.0);
  }
  throw Exception(ErrorCode::kInternal, "scene preset '" + preset_name + "' seed " + std::to_string(seed) +
                                            ": no scene in the area bin after 16 attempts");
}

}  // namespace comap::sim
