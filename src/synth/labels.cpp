#include "synth/labels.h"

#include <cmath>

namespace toi::synth {

const char* rule_name(Rule rule) {
  switch (rule) {
    case Rule::kBottomUp: return "bottom_up";
    case Rule::kTrafficRule: return "traffic_rule";
    case Rule::kSemanticContext: return "semantic_context";
    case Rule::kStaticRoadside: return "static_roadside";
    case Rule::kIntention: return "intention";
  }
  return "?";
}

const char* kind_name(ObjectKind kind) {
  switch (kind) {
    case ObjectKind::kCar: return "car";
    case ObjectKind::kVan: return "van";
    case ObjectKind::kTruck: return "truck";
    case ObjectKind::kPedestrian: return "pedestrian";
    case ObjectKind::kCyclist: return "cyclist";
  }
  return "?";
}

const char* marking_name(Marking marking) {
  switch (marking) {
    case Marking::kNone: return "none";
    case Marking::kDashed: return "dashed";
    case Marking::kSolid: return "solid";
    case Marking::kDoubleSolid: return "double_solid";
  }
  return "?";
}

bool is_vehicle(ObjectKind kind) {
  return kind == ObjectKind::kCar || kind == ObjectKind::kVan || kind == ObjectKind::kTruck;
}

Intention EgoFacts::intention(const RuleConfig& rules) const {
  if (yaw_rate_deg_s > rules.beta_deg_s) return Intention::kLeft;
  if (yaw_rate_deg_s < -rules.beta_deg_s) return Intention::kRight;
  return Intention::kStraight;
}

LabelDecision decide_label(const ObjectFacts& o, const EgoFacts& ego, const RuleConfig& r) {
  const bool ahead = o.ahead_m > 0;
  if (is_vehicle(o.kind) && o.parked) {
    const bool pulling_out = o.entering_ego_path && ahead && o.ahead_m < r.pull_out_near_m;
    return {pulling_out ? 1 : 0, Rule::kStaticRoadside};
  }
  if (!is_vehicle(o.kind)) {
    const bool near = ahead && o.ahead_m < r.person_near_m && std::abs(o.lateral_m) < r.person_lateral_m;
    const bool in_road = o.on_carriageway || o.entering_ego_path;
    return {near && in_road ? 1 : 0, Rule::kSemanticContext};
  }
  const bool follows_ego = o.place == Place::kEgoLane || o.place == Place::kSameDirectionLane;
  if (o.crosses_ego_path && !follows_ego) {
    const Intention intent = ego.intention(r);
    const bool from_opposite_side = (intent == Intention::kLeft && o.side == Side::kRight) ||
                                    (intent == Intention::kRight && o.side == Side::kLeft);
    const bool near = ahead && o.to_conflict_m < r.cross_near_m;
    return {from_opposite_side && near ? 1 : 0, Rule::kIntention};
  }
  if (o.place == Place::kOppositeLane) {
    const bool solid = o.separating_marking == Marking::kSolid ||
                       o.separating_marking == Marking::kDoubleSolid;
    const bool near = ahead && o.ahead_m < r.oncoming_near_m;
    return {!solid && o.lanes_between == 0 && near ? 1 : 0, Rule::kTrafficRule};
  }
  if (o.place == Place::kEgoLane && ahead) {
    const bool near = o.ahead_m < r.near_ahead_m;
    const bool closing = o.ahead_m < r.closing_range_m && o.closing_mps > r.closing_min_mps;
    return {near || closing ? 1 : 0, Rule::kBottomUp};
  }
  if (o.place == Place::kSameDirectionLane && ahead && o.entering_ego_path) {
    return {o.ahead_m < r.cut_in_near_m ? 1 : 0, Rule::kBottomUp};
  }
  return {0, Rule::kBottomUp, /*matched=*/false};
}

Counterfactuals counterfactual_labels(const ObjectFacts& o, const EgoFacts& ego, const RuleConfig& r) {
  Counterfactuals c;
  EgoFacts straight = ego;
  straight.yaw_rate_deg_s = 0;
  c.straight = decide_label(o, straight, r).label;
  ObjectFacts dashed = o;
  if (dashed.separating_marking == Marking::kSolid || dashed.separating_marking == Marking::kDoubleSolid)
    dashed.separating_marking = Marking::kDashed;
  c.no_solid = decide_label(dashed, ego, r).label;
  ObjectFacts kerb = o;
  if (!is_vehicle(kerb.kind)) kerb.on_carriageway = kerb.entering_ego_path = false;
  c.sidewalk = decide_label(kerb, ego, r).label;
  return c;
}

}  // namespace toi::synth
