#include "synth/sim.h"

#include <algorithm>
#include <cmath>

#include "core/error.h"

namespace toi::synth {
namespace {

constexpr double kEgoLength = 4.5, kEgoWidth = 1.8;

double wrap(double a) {
  while (a > M_PI) a -= 2 * M_PI;
  while (a < -M_PI) a += 2 * M_PI;
  return a;
}

// Intelligent Driver Model acceleration.
double idm(double v, double v0, double gap, double lead_v, double a_max, double b, double headway,
           double s0) {
  v0 = std::max(v0, 0.1);
  double acc = a_max * (1.0 - std::pow(v / v0, 4));
  if (gap < 1e8) {
    const double s_star = s0 + std::max(0.0, v * headway + v * (v - lead_v) / (2 * std::sqrt(a_max * b)));
    acc -= a_max * (s_star / std::max(gap, 0.1)) * (s_star / std::max(gap, 0.1));
  }
  return std::clamp(acc, -7.0, a_max);
}

const uint8_t kPaints[][3] = {{235, 235, 235}, {182, 182, 178}, {32, 32, 36},   {82, 82, 88},
                              {40, 40, 175},   {150, 72, 32},   {95, 42, 22},   {60, 100, 45},
                              {40, 185, 215},  {150, 178, 200}, {210, 210, 205}, {60, 60, 120}};
const uint8_t kShirts[][3] = {{40, 40, 170}, {170, 90, 30}, {30, 150, 200}, {200, 200, 200},
                              {40, 40, 40},  {60, 140, 60}, {150, 60, 140}, {90, 90, 90}};

Part box(double x0, double x1, double y0, double y1, double z0, double z1, const uint8_t* c,
         uint8_t semantic, uint8_t decal) {
  Part p{float(x0), float(x1), float(y0), float(y1), float(z0), float(z1), {c[0], c[1], c[2]}, semantic, decal};
  return p;
}

void build_parts(Agent& a, Rng& rng) {
  static const uint8_t tyre[3] = {26, 26, 28};
  const double L = a.length, W = a.width, H = a.height;
  const uint8_t* paint = kPaints[rng.range(0, 11)];
  switch (a.kind) {
    case ObjectKind::kCar: {
      uint8_t cabin[3] = {uint8_t(paint[0] * 0.92), uint8_t(paint[1] * 0.92), uint8_t(paint[2] * 0.92)};
      a.parts.push_back(box(-0.44 * L, 0.44 * L, -0.47 * W, 0.47 * W, 0, 0.4, tyre, 13, 0));
      a.parts.push_back(box(-0.5 * L, 0.5 * L, -0.5 * W, 0.5 * W, 0.32, 0.95, paint, 13, 2));
      a.parts.push_back(box(-0.36 * L, 0.16 * L, -0.44 * W, 0.44 * W, 0.95, H, cabin, 13, 1));
      break;
    }
    case ObjectKind::kVan:
      a.parts.push_back(box(-0.44 * L, 0.44 * L, -0.47 * W, 0.47 * W, 0, 0.42, tyre, 13, 0));
      a.parts.push_back(box(-0.5 * L, 0.5 * L, -0.5 * W, 0.5 * W, 0.34, H, paint, 13, 3));
      break;
    case ObjectKind::kTruck: {
      static const uint8_t cargo_colours[][3] = {{225, 225, 225}, {170, 170, 170}, {40, 90, 160}, {120, 60, 20}};
      const uint8_t* cargo = cargo_colours[rng.range(0, 3)];
      a.parts.push_back(box(-0.47 * L, 0.47 * L, -0.46 * W, 0.46 * W, 0, 0.55, tyre, 14, 0));
      a.parts.push_back(box(0.5 * L - 2.3, 0.5 * L, -0.5 * W, 0.5 * W, 0.45, 3.0, paint, 14, 3));
      a.parts.push_back(box(-0.5 * L, 0.5 * L - 2.45, -0.5 * W, 0.5 * W, 0.9, H, cargo, 14, 2));
      break;
    }
    case ObjectKind::kPedestrian: {
      const uint8_t* shirt = kShirts[rng.range(0, 7)];
      static const uint8_t trousers[][3] = {{60, 40, 30}, {40, 40, 40}, {110, 80, 60}, {140, 140, 150}};
      static const uint8_t skin[][3] = {{140, 170, 210}, {90, 120, 160}, {60, 80, 110}};
      a.parts.push_back(box(-0.12, 0.12, -0.17, 0.17, 0, 0.48 * H, trousers[rng.range(0, 3)], 11, 0));
      a.parts.push_back(box(-0.14, 0.14, -0.25, 0.25, 0.48 * H, 0.85 * H, shirt, 11, 0));
      a.parts.push_back(box(-0.11, 0.11, -0.1, 0.1, 0.86 * H, H, skin[rng.range(0, 2)], 11, 0));
      break;
    }
    case ObjectKind::kCyclist: {
      static const uint8_t frame[][3] = {{30, 30, 30}, {40, 40, 150}, {150, 90, 30}};
      const uint8_t* shirt = kShirts[rng.range(0, 7)];
      static const uint8_t skin[3] = {120, 150, 190};
      a.parts.push_back(box(-0.85, 0.85, -0.07, 0.07, 0, 0.95, frame[rng.range(0, 2)], 18, 0));
      a.parts.push_back(box(-0.15, 0.25, -0.16, 0.16, 0.55, 1.0, kShirts[7], 12, 0));
      a.parts.push_back(box(-0.3, 0.12, -0.23, 0.23, 1.0, 1.52, shirt, 12, 0));
      a.parts.push_back(box(-0.12, 0.1, -0.1, 0.1, 1.52, 1.76, skin, 12, 0));
      break;
    }
  }
}

}  // namespace

// ---- scenarios ------------------------------------------------------------------------------

std::vector<std::string> Scenarios::all_names() {
  return {"following", "traffic", "oncoming", "parked", "pedestrians", "cyclists", "intersection"};
}

Scenarios Scenarios::from_names(const std::vector<std::string>& names) {
  Scenarios s;
  if (names.empty()) return s;
  s = Scenarios{false, false, false, false, false, false, false};
  for (const auto& n : names) {
    if (n == "following") s.following = true;
    else if (n == "traffic") s.traffic = true;
    else if (n == "oncoming") s.oncoming = true;
    else if (n == "parked") s.parked = true;
    else if (n == "pedestrians") s.pedestrians = true;
    else if (n == "cyclists") s.cyclists = true;
    else if (n == "intersection") s.intersection = true;
    else if (n == "all") s = Scenarios{};
    else
      throw Error("synth.scenarios", 0,
                  "unknown scenario '" + n +
                      "' (expected following, traffic, oncoming, parked, pedestrians, cyclists, "
                      "intersection or all)");
  }
  return s;
}

// ---- construction: the ego route -----------------------------------------------------------

DriveSim::DriveSim(const City& city, const SynthConfig& config, uint64_t seed, int frames)
    : city_(city), config_(config), scen_(Scenarios::from_names(config.scenarios)), rng_(seed), seed_(seed) {
  build_route(frames);
  ego_.s = 0;
  const Pose p = ego_path_->at(0);
  ego_.x = p.x;
  ego_.y = p.y;
  ego_.heading = p.heading;
  ego_.v = ego_vmax_[0] * rng_.uniform(0.85, 1.0);
  populate_static();
  // a populated road from the first frame: run the spawners a few times with the ego frozen
  initial_ = true;
  for (int i = 0; i < 40; ++i) spawn_dynamic();
  initial_ = false;
  for (auto& a : agents_) update_pose(a);
  step_ego(0);
}

void DriveSim::build_route(int frames) {
  const Axis ew = Axis::kEastWest, ns = Axis::kNorthSouth;
  RoadRef road{ew, city_.nearest_road(ew, 0.0), +1, 0};
  if (city_.spec(ew, road.index).lanes == 2) road.lane = rng_.range(0, 1);
  const auto& xs = city_.lines(ns);
  int j = static_cast<int>(std::upper_bound(xs.begin(), xs.end(), 0.0) - xs.begin());
  double a = xs[j] - city_.spec(ns, j).outer_half() - rng_.uniform(20, 55);
  ego_path_ = std::make_shared<Path>(a, city_.lane_cross(road), City::heading_of(ew, +1), road);
  const double needed = frames * kFrameDt * 14.0 + 150.0;
  std::vector<std::pair<double, double>> speed_marks;  // (s from, cruise)
  std::vector<std::pair<double, double>> turn_zones;   // s range with the turn speed
  std::vector<double> turn_speed;
  double cruise = rng_.uniform(8.5, 12.5);
  speed_marks.push_back({0, cruise});
  int last_turn = rng_.chance(0.5) ? 1 : -1;
  bool first = true;
  while (ego_path_->length() < needed) {
    const Axis other = road.axis == ew ? ns : ew;
    const auto& cross = city_.lines(other);
    int jc = -1;
    if (road.dir > 0) {
      auto it = std::upper_bound(cross.begin(), cross.end(), a + 1.0);
      if (it != cross.end()) jc = static_cast<int>(it - cross.begin());
    } else {
      auto it = std::lower_bound(cross.begin(), cross.end(), a - 1.0);
      if (it != cross.begin()) jc = static_cast<int>(it - cross.begin()) - 1;
    }
    if (jc < 0) {
      ego_path_->append_straight(needed, road);
      break;
    }
    const double C = cross[jc];
    const RoadSpec& cs = city_.spec(other, jc);
    int turn = 0;
    if (first || !rng_.chance(0.35)) turn = rng_.chance(0.7) ? -last_turn : last_turn;
    first = false;
    Maneuver m;
    m.from = road;
    m.cross_index = jc;
    const double centre_cross = city_.lines(road.axis)[road.index];
    m.cx = road.axis == ew ? C : centre_cross;
    m.cy = road.axis == ew ? centre_cross : C;
    bool turned = false;
    if (turn != 0) {
      const double h = City::heading_of(road.axis, road.dir) + turn * M_PI / 2;
      RoadRef to{other, jc, other == ew ? (std::cos(h) > 0 ? 1 : -1) : (std::sin(h) > 0 ? 1 : -1), 0};
      to.lane = turn > 0 ? 0 : cs.lanes - 1;
      const double radius = turn > 0 ? rng_.uniform(10.5, 14.5) : rng_.uniform(7.5, 9.5);
      const double transition = 3.0;
      const auto disp = Path::turn_displacement(radius, transition);
      const double entry = city_.lane_cross(to) - road.dir * disp.first;
      if ((entry - a) * road.dir > 5.0) {
        ego_path_->append_straight((entry - a) * road.dir, road);
        m.s_entry = ego_path_->length();
        ego_path_->append_turn(turn, radius, transition, road, to);
        m.s_exit = ego_path_->length();
        m.turn = turn;
        m.to = to;
        // turn speed: slow enough to stay above beta for >= 2 s
        const double limit = (m.s_exit - m.s_entry - 2.0) / 2.2;
        turn_zones.push_back({m.s_entry - 1.0, m.s_exit - 1.0});
        turn_speed.push_back(std::min(turn > 0 ? rng_.uniform(5.5, 6.8) : rng_.uniform(4.3, 5.3), limit));
        last_turn = turn;
        road = to;
        const PathSample& end = ego_path_->back();
        a = road.axis == ew ? end.x : end.y;
        turned = true;
      }
    }
    if (!turned) {
      const double near_edge = C - road.dir * cs.carriageway_half();
      const double far_edge = C + road.dir * cs.carriageway_half();
      m.s_entry = ego_path_->length() + (near_edge - a) * road.dir;
      ego_path_->append_straight((far_edge - a) * road.dir, road);
      m.s_exit = ego_path_->length();
      m.turn = 0;
      m.to = road;
      a = far_edge;
    }
    maneuvers_.push_back(m);
    cruise = rng_.uniform(8.5, 12.5);
    speed_marks.push_back({m.s_exit, cruise});
  }
  // speed limit per sample: cruise, turn speed inside turns, braking ahead of them
  const int n = static_cast<int>(ego_path_->length() / Path::kStep) + 1;
  ego_vmax_.assign(n, 10.0);
  for (int i = 0; i < n; ++i) {
    const double s = i * Path::kStep;
    double v = speed_marks.front().second;
    for (const auto& mark : speed_marks)
      if (s >= mark.first) v = mark.second;
    for (size_t t = 0; t < turn_zones.size(); ++t)
      if (s >= turn_zones[t].first && s <= turn_zones[t].second) v = std::min(v, turn_speed[t]);
    ego_vmax_[i] = v;
  }
  for (int i = n - 2; i >= 0; --i)
    ego_vmax_[i] = std::min(ego_vmax_[i], std::sqrt(ego_vmax_[i + 1] * ego_vmax_[i + 1] + 2 * 1.4 * Path::kStep));
}

// ---- helpers --------------------------------------------------------------------------------

RoadRef DriveSim::ego_road() const { return ego_path_->sample(ego_.s).road; }

double DriveSim::along(const RoadRef& road, double x, double y) const {
  return road.axis == Axis::kEastWest ? x : y;
}

std::shared_ptr<Path> DriveSim::lane_path(const RoadRef& lane, double start_along, double length) const {
  const double c = city_.lane_cross(lane);
  const bool ew = lane.axis == Axis::kEastWest;
  auto p = std::make_shared<Path>(ew ? start_along : c, ew ? c : start_along, City::heading_of(lane.axis, lane.dir), lane);
  p->append_straight(length, lane);
  return p;
}

bool DriveSim::space_free(double x, double y, double radius, bool with_parked) const {
  if (std::hypot(x - ego_.x, y - ego_.y) < radius) return false;
  for (const auto& a : agents_)
    if (a.is_vehicle() && (with_parked || !a.parked) && std::hypot(a.x - x, a.y - y) < radius) return false;
  return true;
}

Agent& DriveSim::add_agent(ObjectKind kind, std::shared_ptr<const Path> path, double s, double v) {
  Agent a;
  a.id = next_id_++;
  a.kind = kind;
  a.path = std::move(path);
  a.s = s;
  a.v = a.v_des = v;
  switch (kind) {
    case ObjectKind::kCar:
      a.length = rng_.uniform(4.0, 4.8); a.width = rng_.uniform(1.7, 1.85); a.height = rng_.uniform(1.42, 1.55);
      break;
    case ObjectKind::kVan:
      a.length = rng_.uniform(4.9, 5.5); a.width = rng_.uniform(1.95, 2.05); a.height = rng_.uniform(1.9, 2.25);
      break;
    case ObjectKind::kTruck:
      a.length = rng_.uniform(7.5, 9.5); a.width = 2.45; a.height = rng_.uniform(3.2, 3.7);
      break;
    case ObjectKind::kPedestrian:
      a.length = 0.4; a.width = 0.55; a.height = rng_.uniform(1.55, 1.9);
      break;
    case ObjectKind::kCyclist:
      a.length = 1.75; a.width = 0.55; a.height = 1.76;
      break;
  }
  build_parts(a, rng_);
  update_pose(a);
  agents_.push_back(std::move(a));
  return agents_.back();
}

void DriveSim::update_pose(Agent& a) const {
  const Pose p = a.path->at(a.s);
  // a lane change moves sideways at 1 m/s: the body turns towards the new lane
  const double lat_rate = std::abs(a.d_target - a.d) > 0.02 ? (a.d_target > a.d ? 1.0 : -1.0) : 0.0;
  a.x = p.x - std::sin(p.heading) * a.d;
  a.y = p.y + std::cos(p.heading) * a.d;
  a.heading = p.heading + (a.v > 0.05 ? std::atan2(lat_rate, std::max(a.v, 2.0)) : 0.0);
  a.vx = std::cos(a.heading) * a.v;
  a.vy = std::sin(a.heading) * a.v;
}

void DriveSim::switch_lane(Agent& a, const RoadRef& lane) {
  const double here_cross = lane.axis == Axis::kEastWest ? a.y : a.x;
  const double new_cross = city_.lane_cross(lane);
  a.path = lane_path(lane, along(lane, a.x, a.y), 500);
  a.s = 0;
  // offset of the current position from the new lane, in the new path's left direction
  a.d = (here_cross - new_cross) * -City::right_sign(lane.axis, lane.dir);
  a.d_target = 0;
}

void DriveSim::assign_yield(Agent& a) const {
  const RoadRef r = a.path->sample(a.s).road;
  if (r.index < 0) return;
  for (size_t i = 0; i < maneuvers_.size(); ++i) {
    const Maneuver& m = maneuvers_[i];
    if (m.s_exit + 5 < ego_.s) continue;
    const bool on_cross = r.axis != m.from.axis && r.index == m.cross_index;
    const bool oncoming_left = m.turn > 0 && r.same_road(m.from) && r.dir == -m.from.dir;
    if (!on_cross && !oncoming_left) continue;
    // stop line: before the crossing carriageway, on the agent's approach
    const double centre = r.axis == Axis::kEastWest ? m.cx : m.cy;
    const RoadSpec& crossed = on_cross ? city_.spec(m.from.axis, m.from.index) : city_.spec(m.to.axis, m.cross_index);
    const double stop_along = centre - r.dir * (crossed.carriageway_half() + 5.5);
    const double here = along(r, a.x, a.y);
    const double dist = (stop_along - here) * r.dir;
    if (dist < 0) continue;
    a.yield_maneuver = static_cast<int>(i);
    a.yield_s = a.s + dist;
    return;
  }
}

// ---- spawning -------------------------------------------------------------------------------

void DriveSim::populate_static() {
  const RoadRef er = ego_road();
  struct Range {
    RoadRef road;
    double lo, hi;
  };
  std::vector<Range> ranges;
  const double a_e = along(er, ego_.x, ego_.y);
  ranges.push_back({er, std::min(a_e - 30 * er.dir, a_e + 170 * er.dir), std::max(a_e - 30 * er.dir, a_e + 170 * er.dir)});
  for (const auto& m : maneuvers_) {
    if (m.s_entry - ego_.s > 120 || m.s_exit < ego_.s) continue;
    const Axis cross_axis = m.from.axis == Axis::kEastWest ? Axis::kNorthSouth : Axis::kEastWest;
    const double c = cross_axis == Axis::kEastWest ? m.cx : m.cy;
    ranges.push_back({RoadRef{cross_axis, m.cross_index, 1, -1}, c - 90, c + 90});
    break;
  }
  for (const auto& rg : ranges) {
    const RoadSpec& spec = city_.spec(rg.road.axis, rg.road.index);
    const double line = city_.lines(rg.road.axis)[rg.road.index];
    const Axis other = rg.road.axis == Axis::kEastWest ? Axis::kNorthSouth : Axis::kEastWest;
    for (int dir = -1; dir <= 1; dir += 2) {
      const RoadRef shoulder{rg.road.axis, rg.road.index, dir, -2};
      // parking slots, 6 m
      if (scen_.parked) {
        for (auto slot = static_cast<int64_t>(std::floor(rg.lo / 6.0)); slot * 6.0 < rg.hi; ++slot) {
          const uint64_t key = hash3(uint64_t(int(rg.road.axis)) * 1000003 + uint64_t(rg.road.index), uint64_t(slot),
                                     dir > 0 ? 11 : 12);
          if (!populated_.insert(key).second) continue;
          const double pos = slot * 6.0 + 3.0;
          if (!city_.parking(rg.road.axis, rg.road.index, pos, dir)) continue;
          const int jn = city_.nearest_road(other, pos);
          if (std::abs(pos - city_.lines(other)[jn]) < city_.spec(other, jn).outer_half() + 9.0) continue;
          const double u = unit(hash3(seed_, key));
          if (u > 0.5) continue;
          auto path = lane_path(shoulder, pos + 0.5 * (u - 0.25), 1.0);
          if (!space_free(path->at(0).x, path->at(0).y, 5.2, true)) continue;
          Agent& a = add_agent(u < 0.42 ? ObjectKind::kCar : ObjectKind::kVan, path, 0, 0);
          a.parked = true;
          a.v_des = 0;
        }
      }
      // sidewalk slots, 14 m
      if (scen_.pedestrians || scen_.cyclists) {
        const int side = City::right_sign(rg.road.axis, dir);
        for (auto slot = static_cast<int64_t>(std::floor(rg.lo / 14.0)); slot * 14.0 < rg.hi; ++slot) {
          const uint64_t key = hash3(uint64_t(int(rg.road.axis)) * 1000003 + uint64_t(rg.road.index), uint64_t(slot),
                                     dir > 0 ? 21 : 22);
          if (!populated_.insert(key).second) continue;
          Rng r(hash3(seed_, key));
          if (!r.chance(0.42)) continue;
          const bool cyclist = scen_.cyclists && (!scen_.pedestrians || r.chance(0.18));
          const bool standing = !cyclist && r.chance(0.2);
          const double cross = line + side * (spec.carriageway_half() + r.uniform(0.9, spec.sidewalk - 0.5));
          const double pos = slot * 14.0 + r.uniform(0, 14);
          const int walk = r.chance(0.5) ? 1 : -1;
          const bool ew = rg.road.axis == Axis::kEastWest;
          RoadRef sw{rg.road.axis, rg.road.index, walk, -1};
          sw.index = -1;  // not on a road
          auto path = std::make_shared<Path>(ew ? pos : cross, ew ? cross : pos, City::heading_of(rg.road.axis, walk), sw);
          path->append_straight(400, sw);
          const double v = cyclist ? r.uniform(3.0, 4.5) : standing ? 0.0 : r.uniform(0.9, 1.6);
          add_agent(cyclist ? ObjectKind::kCyclist : ObjectKind::kPedestrian, path, 0, v);
        }
      }
    }
  }
}

void DriveSim::spawn_dynamic() {
  const RoadRef er = ego_road();
  if (er.index < 0) return;
  const RoadSpec& spec = city_.spec(er.axis, er.index);
  const double a_e = along(er, ego_.x, ego_.y);
  const double cruise = std::max(ego_.v, 8.0);
  auto kind_of_vehicle = [this](double truck, double van) {
    const double u = rng_.uniform();
    return u < truck ? ObjectKind::kTruck : u < truck + van ? ObjectKind::kVan : ObjectKind::kCar;
  };
  // following: a lead vehicle in the ego lane
  if (scen_.following && rng_.chance(0.08)) {
    bool has_lead = false;
    for (const auto& a : agents_) {
      if (!a.is_vehicle()) continue;
      const RoadRef r = a.path->sample(a.s).road;
      const double ahead = (along(er, a.x, a.y) - a_e) * er.dir;
      if (r.same_road(er) && r.dir == er.dir && r.lane == er.lane && ahead > -5 && ahead < 120) has_lead = true;
    }
    if (!has_lead) {
      const double start = a_e + er.dir * (initial_ ? rng_.uniform(20, 90) : rng_.uniform(50, 90));
      auto path = lane_path(er, start, 700);
      if (space_free(path->at(0).x, path->at(0).y, 12)) {
        Agent& a = add_agent(kind_of_vehicle(0.15, 0.15), path, 0, cruise * rng_.uniform(0.45, 0.9));
        if (rng_.chance(0.55)) {
          a.brake_at = time_ + rng_.uniform(1.0, 10.0);
          a.brake_for = rng_.uniform(2.5, 6.0);
        }
        assign_yield(a);
      }
    }
  }
  // traffic: the other lane of the ego's direction
  if (scen_.traffic && spec.lanes == 2 && rng_.chance(0.035)) {
    RoadRef lane = er;
    lane.lane = 1 - er.lane;
    const bool behind = rng_.chance(0.4);
    const double start = a_e + er.dir * (behind ? -rng_.uniform(25, 40) : rng_.uniform(50, 90));
    auto path = lane_path(lane, start, 700);
    if (space_free(path->at(0).x, path->at(0).y, 12)) {
      const double v = behind ? ego_.v + rng_.uniform(2.5, 4.5) : cruise * rng_.uniform(0.55, 0.9);
      Agent& a = add_agent(kind_of_vehicle(0.12, 0.15), path, 0, v);
      a.cut_in_candidate = rng_.chance(0.5);
      assign_yield(a);
    }
  }
  // oncoming traffic
  if (scen_.oncoming && rng_.chance(0.075)) {
    RoadRef lane = er;
    lane.dir = -er.dir;
    lane.lane = rng_.range(0, spec.lanes - 1);
    const double start = a_e + er.dir * (initial_ ? rng_.uniform(15, 150) : rng_.uniform(100, 150));
    auto path = lane_path(lane, start, 700);
    if (space_free(path->at(0).x, path->at(0).y, 14)) {
      Agent& a = add_agent(kind_of_vehicle(0.12, 0.15), path, 0, rng_.uniform(7.5, 12.5));
      assign_yield(a);
    }
  }
  // persons crossing the ego's road ahead (at the zebra when an intersection is near)
  bool crossing_active = false;
  for (const auto& a : agents_) crossing_active |= a.crossing && a.s < a.curb_s + 25;
  const bool peds = !crossing_active && scen_.pedestrians && rng_.chance(0.014);
  const bool bikes = !crossing_active && scen_.cyclists && rng_.chance(0.007);
  if (peds || bikes) {
    double pos = a_e + er.dir * rng_.uniform(28, 50);
    const Axis other = er.axis == Axis::kEastWest ? Axis::kNorthSouth : Axis::kEastWest;
    const int jn = city_.nearest_road(other, pos);
    const double centre = city_.lines(other)[jn];
    const double hw_cross = city_.spec(other, jn).carriageway_half();
    if (std::abs(pos - centre) < hw_cross + 12) pos = centre - er.dir * (hw_cross + 2.5);
    const double line = city_.lines(er.axis)[er.index];
    const int from = rng_.chance(0.5) ? 1 : -1;
    const double c0 = line + from * (spec.carriageway_half() + 0.7);
    const double c1 = line - from * (spec.carriageway_half() + 1.2);
    const bool ew = er.axis == Axis::kEastWest;
    RoadRef none{er.axis, -1, 0, -1};
    auto path = std::make_shared<Path>(ew ? pos : c0, ew ? c0 : pos, 0.0, none);
    path->append_line_to(ew ? pos : c1, ew ? c1 : pos, none);
    const int walk = rng_.chance(0.5) ? 1 : -1;
    path->append_line_to(ew ? pos + walk * 300 : c1, ew ? c1 : pos + walk * 300, none);
    const double px = ew ? pos : c0, py = ew ? c0 : pos;
    bool clear = true;
    for (const auto& a : agents_)
      if (a.is_vehicle() && !a.parked && std::hypot(a.x - px, a.y - py) < 30) clear = false;
    if (clear) {
      Agent& a = add_agent(bikes ? ObjectKind::kCyclist : ObjectKind::kPedestrian, path, 0,
                           bikes ? rng_.uniform(3.0, 4.5) : rng_.uniform(1.1, 1.7));
      a.crossing = true;
      a.curb_s = 0.7;
    }
  }
  // cyclists on the shoulder of the ego's side (no parking there)
  if (scen_.cyclists && rng_.chance(0.01) && spec.shoulder >= 2.0) {
    const double start = a_e + er.dir * rng_.uniform(55, 85);
    if (!city_.parking(er.axis, er.index, start, er.dir)) {
      RoadRef shoulder = er;
      shoulder.lane = -2;
      auto path = lane_path(shoulder, start, 500);
      if (space_free(path->at(0).x, path->at(0).y, 6)) add_agent(ObjectKind::kCyclist, path, 0, rng_.uniform(3.5, 5.5));
    }
  }
  // parked cars pulling out in front of the ego
  if (scen_.parked && er.lane == spec.lanes - 1) {
    for (auto& a : agents_) {
      if (!a.parked || a.pulling_out) continue;
      const RoadRef r = a.path->sample(a.s).road;
      if (!r.same_road(er) || r.dir != er.dir) continue;
      const double ahead = (along(er, a.x, a.y) - a_e) * er.dir;
      if (ahead < 18 || ahead > 45 || !rng_.chance(0.15)) continue;
      bool lane_clear = true;
      for (const auto& b : agents_) {
        if (!b.is_vehicle() || b.parked) continue;
        const double bd = (along(er, b.x, b.y) - a_e) * er.dir;
        const RoadRef br = b.path->sample(b.s).road;
        if (br.same_road(er) && br.dir == er.dir && br.lane == er.lane && bd > -8 && bd < ahead + 15) lane_clear = false;
      }
      if (!lane_clear) continue;
      a.pulling_out = true;
      switch_lane(a, er);
      a.v = 0.5;
      a.v_des = rng_.uniform(5.0, 7.5);
      break;
    }
  }
  // cut-ins from the other lane of the ego's direction
  for (auto& a : agents_) {
    if (!a.cut_in_candidate || a.cutting_in) continue;
    const RoadRef r = a.path->sample(a.s).road;
    if (!r.same_road(er) || r.dir != er.dir || r.lane == er.lane) continue;
    const double ahead = (along(er, a.x, a.y) - a_e) * er.dir;
    if (ahead < 12 || ahead > 26 || a.v < ego_.v - 1.5 || !rng_.chance(0.1)) continue;
    a.cutting_in = true;
    a.cut_in_candidate = false;
    switch_lane(a, er);
  }
  // the ego's next intersection
  if (scen_.intersection)
    for (auto& m : maneuvers_)
      if (!m.spawned && m.s_entry - ego_.s < 85 && m.s_exit > ego_.s) {
        m.spawned = true;
        spawn_for_maneuver(m);
      }
}

void DriveSim::spawn_for_maneuver(Maneuver& m) {
  const Axis cross_axis = m.from.axis == Axis::kEastWest ? Axis::kNorthSouth : Axis::kEastWest;
  const RoadSpec& cross_spec = city_.spec(cross_axis, m.cross_index);
  const RoadSpec& from_spec = city_.spec(m.from.axis, m.from.index);
  const double cross_centre = cross_axis == Axis::kEastWest ? m.cx : m.cy;  // along the cross road
  const double from_centre = m.from.axis == Axis::kEastWest ? m.cx : m.cy;
  // cross traffic from both sides, yielding at their stop lines
  for (int q = -1; q <= 1; q += 2) {
    if (!rng_.chance(0.7)) continue;
    const int count = rng_.chance(0.4) ? 2 : 1;
    double dist = rng_.uniform(14, 45);
    for (int i = 0; i < count; ++i) {
      RoadRef lane{cross_axis, m.cross_index, q, rng_.range(0, cross_spec.lanes - 1)};
      const double start = cross_centre - q * (from_spec.carriageway_half() + 5.5 + dist);
      auto path = lane_path(lane, start, 600);
      if (space_free(path->at(0).x, path->at(0).y, 9)) {
        Agent& a = add_agent(rng_.chance(0.15) ? ObjectKind::kVan : ObjectKind::kCar, path, 0, rng_.uniform(6, 10));
        assign_yield(a);
      }
      dist += rng_.uniform(9, 16);
    }
  }
  if (m.turn > 0 && rng_.chance(0.9)) {  // oncoming traffic the left-turning ego crosses
    const int count = rng_.chance(0.5) ? 2 : 1;
    double dist = rng_.uniform(2, 30);
    for (int i = 0; i < count; ++i) {
      RoadRef lane{m.from.axis, m.from.index, -m.from.dir, rng_.range(0, from_spec.lanes - 1)};
      const double start = from_centre + m.from.dir * (cross_spec.carriageway_half() + 5.5 + dist);
      auto path = lane_path(lane, start, 600);
      if (space_free(path->at(0).x, path->at(0).y, 9)) {
        Agent& a = add_agent(rng_.chance(0.15) ? ObjectKind::kVan : ObjectKind::kCar, path, 0, rng_.uniform(6, 10));
        assign_yield(a);
      }
      dist += rng_.uniform(9, 16);
    }
  }
  if (m.turn < 0 && rng_.chance(0.85)) {  // an oncoming car turning left into the ego's new road
    RoadRef lane{m.from.axis, m.from.index, -m.from.dir, 0};
    RoadRef target{cross_axis, m.cross_index, m.to.dir, m.to.lane};  // merges behind the ego
    const double radius = rng_.uniform(9.5, 12.5);
    const auto disp = Path::turn_displacement(radius, 3.0);
    const double entry = city_.lane_cross(target) - lane.dir * disp.first;
    const double start = from_centre + m.from.dir * (cross_spec.carriageway_half() + rng_.uniform(18, 40));
    const double approach = (entry - start) * lane.dir;
    if (approach > 3) {
      const double c = city_.lane_cross(lane);
      const bool ew = lane.axis == Axis::kEastWest;
      auto path = std::make_shared<Path>(ew ? start : c, ew ? c : start, City::heading_of(lane.axis, lane.dir), lane);
      path->append_straight(approach, lane);
      path->append_turn(+1, radius, 3.0, lane, target);
      path->append_straight(400, target);
      if (space_free(path->at(0).x, path->at(0).y, 9)) {
        Agent& a = add_agent(ObjectKind::kCar, path, 0, rng_.uniform(5, 8));
        a.yield_maneuver = static_cast<int>(&m - maneuvers_.data());
        a.yield_s = approach - 1.0;
      }
    }
  }
}

// ---- dynamics -------------------------------------------------------------------------------

double DriveSim::leader_gap(const Agent& a, double* lead_speed) const {
  const double fx = std::cos(a.heading), fy = std::sin(a.heading);
  double best = 1e9;
  *lead_speed = 0;
  auto consider = [&](double x, double y, double vx, double vy, double len, double wid) {
    const double rx = x - a.x, ry = y - a.y;
    const double ahead = rx * fx + ry * fy, lat = -rx * fy + ry * fx;
    if (ahead <= 0 || ahead > 70 || std::abs(lat) > 0.5 * (a.width + wid) + 0.4) return;
    const double gap = ahead - 0.5 * (a.length + len);
    if (gap < best) {
      best = gap;
      *lead_speed = std::max(0.0, vx * fx + vy * fy);
    }
  };
  consider(ego_.x, ego_.y, std::cos(ego_.heading) * ego_.v, std::sin(ego_.heading) * ego_.v, kEgoLength, kEgoWidth);
  for (const auto& b : agents_)
    if (&b != &a) consider(b.x, b.y, b.vx, b.vy, b.length, b.width);
  return best;
}

double DriveSim::ego_leader_gap(double* lead_speed) const {
  double best = 1e9;
  *lead_speed = 0;
  for (const auto& b : agents_) {
    if (b.parked && !b.pulling_out) continue;
    double best_d = 1e9;
    size_t best_j = 0;
    for (size_t j = 0; j < ego_ahead_.size(); ++j) {
      const double d = std::hypot(b.x - ego_ahead_[j].x, b.y - ego_ahead_[j].y);
      if (d < best_d) {
        best_d = d;
        best_j = j;
      }
    }
    if (best_j == 0 || best_d > 0.5 * (kEgoWidth + b.width) + 0.4) continue;
    const double gap = double(best_j) - 0.5 * (kEgoLength + b.length);
    if (gap < best) {
      best = gap;
      const double h = ego_ahead_[best_j].heading;
      *lead_speed = std::max(0.0, b.vx * std::cos(h) + b.vy * std::sin(h));
    }
  }
  return best;
}

void DriveSim::step_agents(double dt) {
  for (auto& a : agents_) {
    if (!a.is_vehicle()) {
      a.s += a.v * dt;
      continue;
    }
    if (a.parked && !a.pulling_out) continue;
    double lead_v = 0;
    double gap = leader_gap(a, &lead_v);
    if (a.yield_maneuver >= 0) {
      const Maneuver& m = maneuvers_[a.yield_maneuver];
      const bool ego_there = ego_.s > m.s_entry - 30 && ego_.s < m.s_exit + 6;
      if (ego_there && a.s < a.yield_s + 0.5 && a.yield_s - a.s < gap) {
        gap = a.yield_s - a.s;
        lead_v = 0;
      }
      if (ego_.s >= m.s_exit + 6) a.yield_maneuver = -1;
    }
    double v_des = a.v_des;
    if (a.brake_at >= 0 && time_ >= a.brake_at) {
      if (time_ < a.brake_at + a.brake_for) v_des = 0;
      else a.brake_at = -1;
    }
    double acc = idm(a.v, v_des, gap, lead_v, 1.5, 2.5, 1.3, 3.0);
    if (v_des == 0) acc = std::min(acc, a.v > 0 ? -2.8 : 0.0);
    a.v = std::max(0.0, a.v + acc * dt);
    a.s += a.v * dt;
    if (a.d != a.d_target) {
      const double rate = 1.0 * dt;
      a.d = std::abs(a.d_target - a.d) < rate ? a.d_target : a.d + (a.d_target > a.d ? rate : -rate);
    }
    if (a.pulling_out && std::abs(a.d) < 0.4) {
      a.parked = false;
      a.pulling_out = false;
    }
    if (a.cutting_in && std::abs(a.d) < 0.2) a.cutting_in = false;
  }
  for (auto& a : agents_) update_pose(a);
}

void DriveSim::step_ego(double dt) {
  // the ego path ahead, every metre, for leaders and conflicts
  ego_ahead_.clear();
  for (int j = 0; j <= 70; ++j) ego_ahead_.push_back(ego_path_->at(ego_.s + j));
  if (dt > 0) {
    double lead_v = 0;
    const double gap = ego_leader_gap(&lead_v);
    const auto idx = std::min(ego_vmax_.size() - 1, static_cast<size_t>(ego_.s / Path::kStep));
    const double acc = idm(ego_.v, ego_vmax_[idx], gap, lead_v, 1.7, 2.2, 1.4, 4.0);
    ego_.v = std::max(0.0, ego_.v + acc * dt);
    ego_.accel = acc;
    if (ego_.v == 0 && acc < 0) ego_.accel = 0;
    ego_.s += ego_.v * dt;
  }
  const Pose p = ego_path_->at(ego_.s);
  ego_.x = p.x;
  ego_.y = p.y;
  ego_.heading = p.heading;
  ego_.kappa = p.kappa;
  ego_.yaw_rate = ego_.v * p.kappa;
}

void DriveSim::step() {
  const int sub = 2;
  for (int i = 0; i < sub; ++i) {
    step_ego(kFrameDt / sub);
    step_agents(kFrameDt / sub);
    time_ += kFrameDt / sub;
  }
  step_ego(0);
  populate_static();
  spawn_dynamic();
  // despawn what is far behind or far away
  const double fx = std::cos(ego_.heading), fy = std::sin(ego_.heading);
  agents_.erase(std::remove_if(agents_.begin(), agents_.end(),
                               [&](const Agent& a) {
                                 const double rx = a.x - ego_.x, ry = a.y - ego_.y;
                                 return rx * fx + ry * fy < -40 || std::hypot(rx, ry) > 260;
                               }),
                agents_.end());
}

// ---- facts for the label rules ----------------------------------------------------------

EgoFacts DriveSim::ego_facts() const {
  EgoFacts e;
  e.yaw_rate_deg_s = ego_.yaw_rate * 180.0 / M_PI;
  e.speed_mps = ego_.v;
  return e;
}

ObjectFacts DriveSim::facts(const Agent& a) const {
  ObjectFacts f;
  f.kind = a.kind;
  const double fx = std::cos(ego_.heading), fy = std::sin(ego_.heading);
  const double rx = a.x - ego_.x, ry = a.y - ego_.y;
  f.ahead_m = rx * fx + ry * fy;
  f.lateral_m = -rx * fy + ry * fx;
  f.closing_mps = ego_.v - (a.vx * fx + a.vy * fy);
  f.side = f.lateral_m > 0 ? Side::kLeft : Side::kRight;
  f.parked = a.parked;
  const RoadRef er = ego_road();
  if (!a.is_vehicle()) {
    const GroundInfo g = city_.ground(a.x, a.y, 0.05);
    f.on_carriageway = g.semantic == 0;
    f.place = g.semantic == 0 ? Place::kOtherRoad : Place::kSidewalk;
    f.entering_ego_path = a.crossing && a.s < a.curb_s + 0.3 && a.v > 0;
    return f;
  }
  const RoadRef r = a.path->sample(a.s).road;
  if (r.lane == -2 || a.parked) {
    f.place = Place::kRoadside;
  } else if (r.same_road(er)) {
    if (r.dir == er.dir) {
      const double w = city_.spec(er.axis, er.index).lane_width;
      f.place = (r.lane == er.lane && std::abs(a.d) < 0.5 * w) ? Place::kEgoLane : Place::kSameDirectionLane;
    } else {
      f.place = Place::kOppositeLane;
      f.lanes_between = r.lane + std::max(0, er.lane);
    }
  } else {
    f.place = Place::kOtherRoad;
  }
  f.entering_ego_path = (a.cutting_in || a.pulling_out) && std::abs(a.d) > 0.3 && r.same_road(er) && r.lane == er.lane;
  if (er.index >= 0) f.separating_marking = city_.centre_marking(er.axis, er.index, along(er, a.x, a.y));
  // conflict: the object's path ahead comes within 2 m of the ego's path ahead, at an angle
  if (!a.parked) {
    const int horizon = static_cast<int>(config_.rules.conflict_horizon_m);
    const double cos_limit = std::cos(25.0 * M_PI / 180.0);
    for (int k = 0; k <= 45 && !f.crosses_ego_path; ++k) {
      const Pose p = a.path->at(a.s + k);
      for (int j = 0; j <= std::min<int>(horizon, int(ego_ahead_.size()) - 1); ++j) {
        const Pose& q = ego_ahead_[j];
        if (std::abs(p.x - q.x) > 2.0 || std::abs(p.y - q.y) > 2.0) continue;
        if (std::hypot(p.x - q.x, p.y - q.y) > 2.0) continue;
        if (std::cos(wrap(p.heading - q.heading)) > cos_limit) continue;
        f.crosses_ego_path = true;
        f.to_conflict_m = k;
        // which side of the ego's path (at the conflict point) the object comes from
        const double cross = std::cos(q.heading) * (a.y - q.y) - std::sin(q.heading) * (a.x - q.x);
        f.side = cross > 0 ? Side::kLeft : Side::kRight;
        break;
      }
    }
  }
  return f;
}

}  // namespace toi::synth
