// Reasons against the synthetic rules (src/eval/reasons.h): agreement per rule and overall, the
// two chances, the drive-bootstrap interval, and the reasons of the objects scored important.
#include "eval/reasons.h"

#include <gtest/gtest.h>

#include <cmath>

namespace toi::eval {
namespace {

// Drive A: 3 bottom_up (2 near, 1 path) and 1 intention (turn); drive B: 2 intention (path),
// 1 unimportant object scored important (reason path) and one with no rule.
std::vector<ReasonedObject> objects() {
  return {{"A", 1, 0.9, "bottom_up", "distance"}, {"A", 1, 0.8, "bottom_up", "distance"},
          {"A", 1, 0.7, "bottom_up", "path"},     {"A", 1, 0.6, "intention", "turn"},
          {"B", 1, 0.4, "intention", "path"},     {"B", 1, 0.3, "intention", "path"},
          {"B", 0, 0.6, "none", "path"},          {"B", 1, 0.9, "", "distance"}};
}

TEST(Reasons, AgreementPerRuleAndOverallBesideChance) {
  BootstrapOptions options;
  options.resamples = 200;
  const ReasonReport r = reason_report(objects(), ReasonKind::kBoxCues, 0.5, options);
  ASSERT_EQ(r.per_rule.size(), 2u);  // only rules with checked objects
  EXPECT_EQ(r.per_rule[0].rule, "bottom_up");
  EXPECT_EQ(r.per_rule[0].objects, 3);
  EXPECT_DOUBLE_EQ(r.per_rule[0].agreement, 2.0 / 3.0);
  // 6 checked objects; reasons given: distance 2, path 3, turn 1. bottom_up accepts distance,
  // closing, lateral: 2 of 6; intention accepts turn: 1 of 6.
  EXPECT_DOUBLE_EQ(r.per_rule[0].chance, 2.0 / 6.0);
  EXPECT_EQ(r.per_rule[1].rule, "intention");
  EXPECT_DOUBLE_EQ(r.per_rule[1].agreement, 1.0 / 3.0);
  EXPECT_DOUBLE_EQ(r.per_rule[1].chance, 1.0 / 6.0);
  // Found (scored >= 0.5): all 3 bottom_up objects, 1 of the 3 intention ones.
  EXPECT_DOUBLE_EQ(r.per_rule[0].found, 1.0);
  EXPECT_DOUBLE_EQ(r.per_rule[1].found, 1.0 / 3.0);
  EXPECT_DOUBLE_EQ(r.overall.found, 4.0 / 6.0);
  EXPECT_EQ(r.overall.objects, 6);
  EXPECT_DOUBLE_EQ(r.overall.agreement, 3.0 / 6.0);
  // The best constant: distance, closing and lateral are each accepted by the 3 bottom_up objects.
  EXPECT_DOUBLE_EQ(r.overall.chance, 3.0 / 6.0);
  EXPECT_EQ(r.drives, 2);
  EXPECT_LE(r.overall.ci95.lo, r.overall.agreement);
  EXPECT_GE(r.overall.ci95.hi, r.overall.agreement);
  EXPECT_EQ(r.overall.ci95.resamples, 200);
  // Scored >= 0.5: distance 3 (one without a rule), path 2, turn 1.
  EXPECT_EQ(r.scored_important, 6);
  ASSERT_FALSE(r.important_reasons.empty());
  EXPECT_EQ(r.important_reasons[0], (std::pair<std::string, int64_t>{"distance", 3}));
  const std::string md = reasons_markdown(r, "cue_shapley");
  EXPECT_NE(md.find("| bottom_up"), std::string::npos);
  EXPECT_NE(md.find("found"), std::string::npos);
}

TEST(Reasons, GuidanceMappingAndNoBootstrap) {
  BootstrapOptions none;
  none.resamples = 0;
  std::vector<ReasonedObject> o = {{"A", 1, 0.9, "static_roadside", "bottom_up"},
                                   {"A", 1, 0.9, "semantic_context", "intention"}};
  const ReasonReport r = reason_report(o, ReasonKind::kGuidance, 0.5, none);
  EXPECT_DOUBLE_EQ(r.overall.agreement, 0.5);
  EXPECT_TRUE(std::isnan(r.overall.ci95.lo));
  EXPECT_EQ(rule_reasons(ReasonKind::kGuidance).size(), rule_reasons(ReasonKind::kBoxCues).size());
}

}  // namespace
}  // namespace toi::eval
