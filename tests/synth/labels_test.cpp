// The label rules on constructed scenes: each rule flips its label on the one fact it is about.
#include <gtest/gtest.h>

#include "synth/labels.h"

namespace toi::synth {
namespace {

const RuleConfig kRules;
const EgoFacts kStraight{0.0, 8.0};
const EgoFacts kLeft{12.0, 5.0};    // deg/s, + = left
const EgoFacts kRight{-12.0, 5.0};

ObjectFacts oncoming(Marking marking, double ahead) {
  ObjectFacts o;
  o.kind = ObjectKind::kCar;
  o.place = Place::kOppositeLane;
  o.ahead_m = ahead;
  o.lateral_m = 3.4;
  o.closing_mps = 18;
  o.separating_marking = marking;
  return o;
}

TEST(SynthLabels, OncomingCarFlipsWithTheSolidLine) {
  const auto solid = decide_label(oncoming(Marking::kSolid, 15), kStraight, kRules);
  const auto none = decide_label(oncoming(Marking::kNone, 15), kStraight, kRules);
  EXPECT_EQ(solid.label, 0);
  EXPECT_EQ(none.label, 1);
  EXPECT_EQ(solid.rule, Rule::kTrafficRule);
  EXPECT_EQ(none.rule, Rule::kTrafficRule);
  EXPECT_EQ(decide_label(oncoming(Marking::kDoubleSolid, 15), kStraight, kRules).label, 0);
  EXPECT_EQ(decide_label(oncoming(Marking::kDashed, 15), kStraight, kRules).label, 1);
  // far, or beyond another opposite lane: not important whatever the marking
  EXPECT_EQ(decide_label(oncoming(Marking::kNone, 70), kStraight, kRules).label, 0);
  ObjectFacts far_lane = oncoming(Marking::kNone, 15);
  far_lane.lanes_between = 1;
  EXPECT_EQ(decide_label(far_lane, kStraight, kRules).label, 0);
}

TEST(SynthLabels, PedestrianOnSidewalkVersusRoad) {
  ObjectFacts p;
  p.kind = ObjectKind::kPedestrian;
  p.ahead_m = 14;
  p.lateral_m = -4;
  p.place = Place::kSidewalk;
  const auto sidewalk = decide_label(p, kStraight, kRules);
  EXPECT_EQ(sidewalk.label, 0);
  EXPECT_EQ(sidewalk.rule, Rule::kSemanticContext);
  p.on_carriageway = true;
  EXPECT_EQ(decide_label(p, kStraight, kRules).label, 1);
  p.on_carriageway = false;
  p.entering_ego_path = true;  // stepping off the curb
  EXPECT_EQ(decide_label(p, kStraight, kRules).label, 1);
  p.kind = ObjectKind::kCyclist;
  p.entering_ego_path = false;
  EXPECT_EQ(decide_label(p, kStraight, kRules).label, 0);
  p.on_carriageway = true;
  EXPECT_EQ(decide_label(p, kStraight, kRules).label, 1);
  p.ahead_m = 80;  // on the road but far
  EXPECT_EQ(decide_label(p, kStraight, kRules).label, 0);
}

TEST(SynthLabels, ParkedCarIsUnimportantEvenWhenNear) {
  ObjectFacts c;
  c.kind = ObjectKind::kVan;
  c.place = Place::kRoadside;
  c.parked = true;
  c.ahead_m = 7;
  c.lateral_m = -2.9;
  c.closing_mps = 8;  // the ego drives towards it
  const auto parked = decide_label(c, kStraight, kRules);
  EXPECT_EQ(parked.label, 0);
  EXPECT_EQ(parked.rule, Rule::kStaticRoadside);
  // the same car pulling out into the ego lane is important
  c.entering_ego_path = true;
  const auto pulling = decide_label(c, kStraight, kRules);
  EXPECT_EQ(pulling.label, 1);
  EXPECT_EQ(pulling.rule, Rule::kStaticRoadside);
  // a moving car at the same spot in the ego lane is a bottom-up case
  ObjectFacts lead = c;
  lead.parked = false;
  lead.entering_ego_path = false;
  lead.place = Place::kEgoLane;
  EXPECT_EQ(decide_label(lead, kStraight, kRules).rule, Rule::kBottomUp);
  EXPECT_EQ(decide_label(lead, kStraight, kRules).label, 1);
}

TEST(SynthLabels, CrossingVehicleMattersOnlyWhileTurningAwayFromIt) {
  ObjectFacts x;
  x.kind = ObjectKind::kCar;
  x.place = Place::kOtherRoad;
  x.ahead_m = 18;
  x.lateral_m = -9;
  x.crosses_ego_path = true;
  x.to_conflict_m = 12;
  x.side = Side::kRight;
  const auto left = decide_label(x, kLeft, kRules);
  const auto straight = decide_label(x, kStraight, kRules);
  EXPECT_EQ(left.label, 1);
  EXPECT_EQ(straight.label, 0);
  EXPECT_EQ(decide_label(x, kRight, kRules).label, 0);
  EXPECT_EQ(left.rule, Rule::kIntention);
  EXPECT_EQ(straight.rule, Rule::kIntention);
  x.side = Side::kLeft;  // mirrored
  EXPECT_EQ(decide_label(x, kRight, kRules).label, 1);
  EXPECT_EQ(decide_label(x, kLeft, kRules).label, 0);
  x.to_conflict_m = 60;  // far from the conflict point
  EXPECT_EQ(decide_label(x, kRight, kRules).label, 0);
}

// The counterfactual labels of the side file: each changes only the fact its rule is about.
TEST(SynthLabels, CounterfactualsFlipOnlyTheirOwnRule) {
  const Counterfactuals solid = counterfactual_labels(oncoming(Marking::kSolid, 15), kStraight, kRules);
  EXPECT_EQ(solid.no_solid, 1);  // the solid line removed: the near oncoming car matters
  EXPECT_EQ(solid.straight, 0);
  EXPECT_EQ(solid.sidewalk, 0);
  EXPECT_EQ(counterfactual_labels(oncoming(Marking::kSolid, 70), kStraight, kRules).no_solid, 0);  // far

  ObjectFacts x;  // a crossing car on the ego's right while it turns left
  x.kind = ObjectKind::kCar;
  x.place = Place::kOtherRoad;
  x.ahead_m = 18;
  x.crosses_ego_path = true;
  x.to_conflict_m = 12;
  x.side = Side::kRight;
  ASSERT_EQ(decide_label(x, kLeft, kRules).label, 1);
  const Counterfactuals turning = counterfactual_labels(x, kLeft, kRules);
  EXPECT_EQ(turning.straight, 0);  // going straight, it no longer matters
  EXPECT_EQ(turning.no_solid, 1);
  EXPECT_EQ(turning.sidewalk, 1);

  ObjectFacts p;  // a pedestrian on the road near ahead
  p.kind = ObjectKind::kPedestrian;
  p.ahead_m = 14;
  p.lateral_m = -2;
  p.on_carriageway = true;
  ASSERT_EQ(decide_label(p, kStraight, kRules).label, 1);
  const Counterfactuals person = counterfactual_labels(p, kStraight, kRules);
  EXPECT_EQ(person.sidewalk, 0);
  EXPECT_EQ(person.straight, 1);
  EXPECT_EQ(person.no_solid, 1);

  ObjectFacts behind;  // a car behind the ego in another lane: no rule makes a case of it
  behind.place = Place::kSameDirectionLane;
  behind.ahead_m = -10;
  const LabelDecision d = decide_label(behind, kStraight, kRules);
  EXPECT_FALSE(d.matched);
  EXPECT_EQ(d.label, 0);
  EXPECT_TRUE(decide_label(oncoming(Marking::kSolid, 15), kStraight, kRules).matched);
}

TEST(SynthLabels, IntentionFollowsTheYawRateAgainstBeta) {
  EXPECT_EQ((EgoFacts{2.0, 5}).intention(kRules), Intention::kStraight);
  EXPECT_EQ((EgoFacts{2.5, 5}).intention(kRules), Intention::kLeft);
  EXPECT_EQ((EgoFacts{-2.5, 5}).intention(kRules), Intention::kRight);
  RuleConfig strict = kRules;
  strict.beta_deg_s = 3.0;
  EXPECT_EQ((EgoFacts{2.5, 5}).intention(strict), Intention::kStraight);
}

TEST(SynthLabels, LeadVehicleCloseOrClosingIsImportantFarIsNot) {
  ObjectFacts l;
  l.kind = ObjectKind::kCar;
  l.place = Place::kEgoLane;
  l.ahead_m = 12;
  EXPECT_EQ(decide_label(l, kStraight, kRules).label, 1);
  l.ahead_m = 35;
  l.closing_mps = 0.2;
  EXPECT_EQ(decide_label(l, kStraight, kRules).label, 0);
  l.closing_mps = 3.0;
  EXPECT_EQ(decide_label(l, kStraight, kRules).label, 1);
  l.ahead_m = 70;
  EXPECT_EQ(decide_label(l, kStraight, kRules).label, 0);
  l.ahead_m = -5;  // beside / behind
  EXPECT_EQ(decide_label(l, kStraight, kRules).label, 0);
  // the other lane of the ego's direction: only a cut-in matters
  ObjectFacts n;
  n.kind = ObjectKind::kTruck;
  n.place = Place::kSameDirectionLane;
  n.ahead_m = 16;
  n.lateral_m = 3.4;
  EXPECT_EQ(decide_label(n, kStraight, kRules).label, 0);
  n.entering_ego_path = true;
  EXPECT_EQ(decide_label(n, kStraight, kRules).label, 1);
  EXPECT_EQ(decide_label(n, kStraight, kRules).rule, Rule::kBottomUp);
  // same-direction traffic is never an intention case, even when the ego turns
  n.crosses_ego_path = true;
  n.side = Side::kRight;
  EXPECT_EQ(decide_label(n, kLeft, kRules).rule, Rule::kBottomUp);
}

}  // namespace
}  // namespace toi::synth
