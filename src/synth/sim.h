#pragma once
// One drive of the synthetic world: the ego route (straight segments and 90 degree turns through
// intersections), the ego's speed (car-following + curve speed), and every other road user with
// its behaviour (lead cars that brake, lane changers, oncoming traffic, parked cars that pull
// out, pedestrians and cyclists on sidewalks or crossing, cross traffic that yields).
// Deterministic: everything random comes from one Rng seeded per drive.
#include <memory>
#include <set>
#include <string>
#include <vector>

#include "synth/config.h"
#include "synth/labels.h"
#include "synth/random.h"
#include "synth/world.h"

namespace toi::synth {

// Scenario families a drive draws its road users from (`--scenarios`).
struct Scenarios {
  bool following = true;     // lead vehicles in the ego lane, some braking
  bool traffic = true;       // vehicles in the other lane of the ego's direction, cut-ins
  bool oncoming = true;      // oncoming traffic
  bool parked = true;        // parked vehicles, some pulling out
  bool pedestrians = true;   // pedestrians on sidewalks and crossing
  bool cyclists = true;      // cyclists on sidewalks, shoulders and crossing
  bool intersection = true;  // cross traffic and turning conflicts at the ego's intersections
  // From names (empty: all); throws toi::Error naming an unknown scenario.
  static Scenarios from_names(const std::vector<std::string>& names);
  static std::vector<std::string> all_names();
};

// A box part of an object in its own frame (x forward, y left, z up; metres).
struct Part {
  float x0, x1, y0, y1, z0, z1;
  uint8_t bgr[3];
  uint8_t semantic;  // Cityscapes train id
  uint8_t decal;     // 0 none, 1 windows all round, 2 lights, 3 windscreen + lights
};

struct Agent {
  int id = 0;  // obj_id of the TOI file (1-based, stable over the drive)
  ObjectKind kind = ObjectKind::kCar;
  std::shared_ptr<const Path> path;
  double s = 0, v = 0, v_des = 0;   // arc length on the path, speed, desired speed
  double d = 0, d_target = 0;       // lateral offset from the path (+ left), for lane changes
  double length = 4.4, width = 1.8, height = 1.5;
  bool parked = false, pulling_out = false, cutting_in = false, cut_in_candidate = false;
  bool crossing = false;            // person/cyclist crossing the road
  double curb_s = 0;                // crossing: path s where the carriageway begins
  int yield_maneuver = -1;          // waits at yield_s while the ego uses this intersection
  double yield_s = 0;
  double brake_at = -1, brake_for = 0;  // lead car: brake to a stop at this time, for so long
  std::vector<Part> parts;
  // pose (updated every step)
  double x = 0, y = 0, heading = 0, vx = 0, vy = 0;
  bool is_vehicle() const { return synth::is_vehicle(kind); }
};

struct EgoState {
  double s = 0, v = 0, accel = 0, x = 0, y = 0, heading = 0, yaw_rate = 0;  // rad/s, + left
  double kappa = 0;
};

// An intersection on the ego route.
struct Maneuver {
  int turn = 0;  // +1 left, -1 right, 0 straight
  double s_entry = 0, s_exit = 0;  // ego path arc length where it enters / leaves
  double cx = 0, cy = 0;           // intersection centre
  RoadRef from, to;                // ego lanes before and after
  int cross_index = 0;             // the crossing road (axis opposite to from.axis)
  bool spawned = false;
};

class DriveSim {
 public:
  static constexpr double kFrameDt = 0.1;  // 10 FPS
  DriveSim(const City& city, const SynthConfig& config, uint64_t seed, int frames);

  void step();  // advances one frame
  const EgoState& ego() const { return ego_; }
  const std::vector<Agent>& agents() const { return agents_; }
  const std::vector<Maneuver>& maneuvers() const { return maneuvers_; }
  const Path& ego_path() const { return *ego_path_; }
  RoadRef ego_road() const;
  double time() const { return time_; }

  EgoFacts ego_facts() const;
  ObjectFacts facts(const Agent& agent) const;  // everything decide_label looks at

 private:
  void build_route(int frames);
  void populate_static();
  void spawn_dynamic();
  void spawn_for_maneuver(Maneuver& m);
  void step_agents(double dt);
  void step_ego(double dt);
  void update_pose(Agent& a) const;
  void assign_yield(Agent& a) const;
  double leader_gap(const Agent& a, double* lead_speed) const;
  double ego_leader_gap(double* lead_speed) const;
  // no (moving, or with_parked: any) vehicle nor the ego within radius of (x, y)
  bool space_free(double x, double y, double radius, bool with_parked = false) const;
  double along(const RoadRef& road, double x, double y) const;
  std::shared_ptr<Path> lane_path(const RoadRef& lane, double start_along, double length) const;
  Agent& add_agent(ObjectKind kind, std::shared_ptr<const Path> path, double s, double v);
  void switch_lane(Agent& a, const RoadRef& lane);

  const City& city_;
  const SynthConfig& config_;
  Scenarios scen_;
  Rng rng_;
  uint64_t seed_;
  std::shared_ptr<Path> ego_path_;
  std::vector<double> ego_vmax_;  // curve / cruise speed limit per path sample
  std::vector<Maneuver> maneuvers_;
  EgoState ego_;
  std::vector<Agent> agents_;
  std::set<uint64_t> populated_;  // static slots already filled
  int next_id_ = 1;
  double time_ = 0;
  bool initial_ = false;  // filling the world before the first frame
  // ego path ahead, sampled every metre (for conflicts), rebuilt each frame
  std::vector<Pose> ego_ahead_;
};

}  // namespace toi::synth
