#pragma once
// The label rules of the synthetic world: a pure function from what is true about one object
// (relative to the ego car) to its importance label and the rule that decided it.
// docs/synth.md states the rules in words; tests call decide_label on constructed scenes.
#include <string>

#include "synth/config.h"

namespace toi::synth {

enum class ObjectKind { kCar, kVan, kTruck, kPedestrian, kCyclist };
enum class Marking { kNone, kDashed, kSolid, kDoubleSolid };  // centre marking of a road segment
enum class Intention { kStraight, kLeft, kRight };            // from the ego yaw rate vs beta
enum class Side { kNone, kLeft, kRight };                     // of the ego's heading
// Where a vehicle is relative to the ego's road (the road the ego is on).
enum class Place {
  kEgoLane,            // the ego's lane, same direction
  kSameDirectionLane,  // another lane of the ego's direction
  kOppositeLane,       // a lane of the opposite direction of the ego's road
  kRoadside,           // parking strip / shoulder
  kSidewalk,           // sidewalk, curb, grass
  kOtherRoad,          // on another road (cross street) or inside an intersection
};
enum class Rule { kBottomUp, kTrafficRule, kSemanticContext, kStaticRoadside, kIntention };
constexpr int kNumRules = 5;

const char* rule_name(Rule rule);        // "bottom_up", "traffic_rule", ...
const char* kind_name(ObjectKind kind);  // "car", "van", ...
const char* marking_name(Marking marking);
bool is_vehicle(ObjectKind kind);

// Everything the rules look at, for one object at one frame (metres, m/s, ego frame).
struct ObjectFacts {
  ObjectKind kind = ObjectKind::kCar;
  Place place = Place::kEgoLane;
  double ahead_m = 0;        // distance ahead of the ego along its heading (+ ahead)
  double lateral_m = 0;      // offset from the ego lane centre (+ left)
  double closing_mps = 0;    // rate at which the gap to the ego shrinks (+ closing)
  bool parked = false;       // a stationary vehicle at the roadside
  bool entering_ego_path = false;  // cutting in, pulling out, or stepping off the curb
  bool on_carriageway = false;     // person/cyclist: standing or moving on the road surface
  int lanes_between = 0;           // opposite lane: lanes between it and the ego lane
  Marking separating_marking = Marking::kNone;  // opposite lane: centre marking beside it
  bool crosses_ego_path = false;   // its path crosses the ego's path within the horizon
  double to_conflict_m = 0;        // ... at this distance ahead of the object
  Side side = Side::kNone;         // side of the ego it is on; crossing: the side of the ego's
                                   // path (at the conflict point) it approaches from
};

struct EgoFacts {
  double yaw_rate_deg_s = 0;  // + = turning left
  double speed_mps = 0;
  Intention intention(const RuleConfig& rules) const;  // left/right when |yaw| > beta
};

struct LabelDecision {
  int label = 0;  // 1 important
  Rule rule = Rule::kBottomUp;
  bool matched = true;  // false: no rule made a case of the object (the bottom-up default, 0)
};

// The labels the rules give in three changed worlds (what the guidance modules exist for):
struct Counterfactuals {
  int straight = 0;  // the ego going straight (yaw rate 0): the intention rule's vehicles
  int no_solid = 0;  // a dashed marking where a solid one separates an oncoming vehicle
  int sidewalk = 0;  // a person or cyclist on the sidewalk instead of on / stepping onto the road
};

// The rules, first match wins (docs/synth.md):
//  static roadside  parked vehicles: important only while pulling out into the ego lane, near
//  semantic context pedestrians/cyclists: important on the road (or stepping onto it) near ahead
//  intention        vehicles whose path crosses the ego's: important while the ego turns left
//                   and they are on its right (mirrored for right turns), else not
//  traffic rule     oncoming vehicles: unimportant behind a solid marking or another lane;
//                   important when near with a dashed or no marking
//  bottom-up        the rest: important in the ego lane when near or closing, or cutting in
LabelDecision decide_label(const ObjectFacts& object, const EgoFacts& ego, const RuleConfig& rules);
// decide_label on the three changed worlds above (each the same object and ego otherwise).
Counterfactuals counterfactual_labels(const ObjectFacts& object, const EgoFacts& ego, const RuleConfig& rules);

}  // namespace toi::synth
