// Metrics per rule group on a constructed score list whose per-rule APs are known by hand.
#include <gtest/gtest.h>

#include "core/error.h"
#include "eval/metrics.h"
#include "eval/per_rule.h"

namespace toi::eval {
namespace {

// Two drives. Negatives score 0.5 (n1, traffic_rule), 0.3 (n2, none), 0.1 (n3, intention).
// traffic_rule positives score 0.9 and 0.8: above every negative, AP 1.
// intention positives score 0.4 and 0.2: ranked 0.5 (neg), 0.4 (pos), 0.3 (neg), 0.2 (pos), 0.1:
// precision at the two positives 1/2 and 2/4, AP = (1/2 + 2/4) / 2 = 0.5.
struct Scene {
  std::vector<ScoredObject> objects;
  std::vector<std::string> rules;
  void add(const char* drive, int obj, int label, double score, const char* rule) {
    objects.push_back({drive, 0, obj, label, score});
    rules.push_back(rule);
  }
};

Scene scene() {
  Scene s;
  s.add("0001", 1, 1, 0.9, "traffic_rule");
  s.add("0001", 2, 1, 0.4, "intention");
  s.add("0001", 3, 0, 0.5, "traffic_rule");
  s.add("0001", 4, 0, 0.3, "none");
  s.add("0002", 1, 1, 0.8, "traffic_rule");
  s.add("0002", 2, 1, 0.2, "intention");
  s.add("0002", 3, 0, 0.1, "intention");
  return s;
}

TEST(PerRule, EachGroupIsItsPositivesAgainstAllNegatives) {
  const Scene s = scene();
  EvalConfig config;
  config.bootstrap = 200;
  const auto groups = evaluate_per_rule(s.objects, s.rules, config, {"intention", "traffic_rule"});
  ASSERT_EQ(groups.size(), 2u);  // `none` has no positive; order as asked
  EXPECT_EQ(groups[0].rule, "intention");
  EXPECT_EQ(groups[1].rule, "traffic_rule");
  EXPECT_EQ(groups[0].metrics.objects, 5);  // 2 positives + 3 negatives
  EXPECT_EQ(groups[0].metrics.positives, 2);
  EXPECT_NEAR(groups[0].metrics.ap, 0.5, 1e-12);
  EXPECT_NEAR(groups[1].metrics.ap, 1.0, 1e-12);
  // At 0.5 the intention group has no true positive (0.4, 0.2 < 0.5) and one false positive (0.5).
  EXPECT_EQ(groups[0].metrics.confusion.tp, 0);
  EXPECT_EQ(groups[0].metrics.confusion.fp, 1);
  EXPECT_GT(groups[1].ap_ci95.resamples, 0);
  EXPECT_LE(groups[1].ap_ci95.lo, 1.0);
  // The overall AP mixes both rules and hides the weak one.
  std::vector<double> scores;
  std::vector<int> labels;
  for (const auto& o : s.objects) scores.push_back(o.score), labels.push_back(o.label);
  const double overall = average_precision(scores, labels);
  EXPECT_GT(overall, groups[0].metrics.ap);
  EXPECT_LT(overall, groups[1].metrics.ap);
}

TEST(PerRule, UnlistedRulesFollowAlphabeticallyAndLengthsMustMatch) {
  Scene s = scene();
  s.add("0002", 9, 1, 0.7, "bottom_up");
  EvalConfig config;
  config.bootstrap = 0;
  const auto groups = evaluate_per_rule(s.objects, s.rules, config, {"traffic_rule"});
  ASSERT_EQ(groups.size(), 3u);
  EXPECT_EQ(groups[0].rule, "traffic_rule");
  EXPECT_EQ(groups[1].rule, "bottom_up");
  EXPECT_EQ(groups[2].rule, "intention");
  EXPECT_EQ(groups[1].ap_ci95.resamples, 0);  // no bootstrap asked
  s.rules.pop_back();
  EXPECT_THROW(evaluate_per_rule(s.objects, s.rules, config), Error);
}

}  // namespace
}  // namespace toi::eval
