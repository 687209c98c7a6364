// The seeded ablation table: means, spreads and paired intervals of constructed rows.
#include <gtest/gtest.h>

#include <random>

#include "eval/seed_table.h"

namespace toi::eval {
namespace {

// 8 drives x 40 objects; the row's scores are the labels plus noise of the given size.
std::vector<ScoredObject> row_objects(double noise, uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(0, 1);
  std::vector<ScoredObject> out;
  for (int d = 0; d < 8; ++d)
    for (int i = 0; i < 40; ++i) {
      const int label = (i % 5 == 0) ? 1 : 0;
      out.push_back({"d" + std::to_string(d), i, i, label, 0.5 * label + noise * u(rng)});
    }
  return out;
}

TEST(SeededTable, BetterRowIsAheadWithAnIntervalAboveZero) {
  SeededRow weak{"#1", {row_objects(2.0, 1), row_objects(2.0, 2), row_objects(2.0, 3)}, {}};
  SeededRow strong{"#4", {row_objects(0.6, 1), row_objects(0.6, 2), row_objects(0.6, 3)}, {}};
  strong.per_rule = {{{"traffic_rule", {}, {}}}, {{"traffic_rule", {}, {}}}, {{"traffic_rule", {}, {}}}};
  for (size_t s = 0; s < 3; ++s) strong.per_rule[s][0].metrics.ap = 0.5 + 0.1 * static_cast<double>(s);
  BootstrapOptions options;
  options.resamples = 300;
  const auto stats = seeded_row_stats({weak, strong}, options);
  ASSERT_EQ(stats.size(), 2u);
  EXPECT_GT(stats[1].ap_mean, stats[0].ap_mean);
  EXPECT_GT(stats[0].ap_std, 0.0);
  EXPECT_TRUE(std::isnan(stats[0].diff_ci95.lo));  // the reference row
  EXPECT_GT(stats[1].diff_ci95.lo, 0.0);
  EXPECT_NEAR(stats[1].diff_mean, stats[1].ap_mean - stats[0].ap_mean, 1e-12);
  EXPECT_LE(stats[1].ap_ci95.lo, stats[1].ap_mean);
  EXPECT_GE(stats[1].ap_ci95.hi, stats[1].ap_mean);
  ASSERT_EQ(stats[1].rule_ap.size(), 1u);
  EXPECT_NEAR(stats[1].rule_ap[0].second, 0.6, 1e-12);
  const std::string table = seeded_table({weak, strong}, stats);
  EXPECT_NE(table.find("AP - #1 [paired 95 % CI]"), std::string::npos) << table;
  EXPECT_NE(table.find("AP traffic_rule"), std::string::npos) << table;
  EXPECT_NE(table.find("60.0"), std::string::npos) << table;
}

// Two rule groups: the full row scores both well; the ablated row is the same except that the
// positives of rule "a" get noisy scores. Only group "a" may differ, and it must, beyond noise.
TEST(SeededTable, RuleDifferenceIsPairedAndOnlyWhereTheRowIsWorse) {
  SeededRow full{"#4", {}, {}, {}}, ablated{"#3", {}, {}, {}};
  for (uint64_t s = 0; s < 3; ++s) {
    auto objects = row_objects(0.6, s + 1);
    std::vector<std::string> rules;
    for (const auto& o : objects) rules.push_back(o.label == 0 ? "none" : (o.obj_id % 2 == 0 ? "a" : "b"));
    auto worse = objects;
    std::mt19937_64 rng(s + 10);
    for (size_t i = 0; i < worse.size(); ++i)
      if (rules[i] == "a") worse[i].score = std::uniform_real_distribution<double>(0, 0.6)(rng);
    for (SeededRow* row : {&full, &ablated}) {
      row->per_rule.push_back({{"a", {}, {}}, {"b", {}, {}}});
      row->rules.push_back(rules);
    }
    full.seeds.push_back(objects);
    ablated.seeds.push_back(worse);
  }
  BootstrapOptions options;
  options.resamples = 300;
  const auto diffs = rule_differences({ablated, full}, options, 1);
  ASSERT_EQ(diffs.size(), 2u);
  EXPECT_TRUE(diffs[1].empty());  // the reference itself
  ASSERT_EQ(diffs[0].size(), 2u);
  EXPECT_EQ(diffs[0][0].rule, "a");
  EXPECT_GT(diffs[0][0].mean, 0.05);
  EXPECT_GT(diffs[0][0].ci95.lo, 0.0);
  EXPECT_EQ(diffs[0][1].rule, "b");  // identical objects and scores: exactly no difference
  EXPECT_DOUBLE_EQ(diffs[0][1].mean, 0.0);
  EXPECT_DOUBLE_EQ(diffs[0][1].ci95.lo, 0.0);
  EXPECT_DOUBLE_EQ(diffs[0][1].ci95.hi, 0.0);
  const std::string table = rule_difference_table({ablated, full}, diffs, 1);
  EXPECT_NE(table.find("AP a: #4 - row [paired 95 % CI]"), std::string::npos) << table;
  EXPECT_NE(table.find("+0.0 [0.0, 0.0]"), std::string::npos) << table;
  // Rows without rule side files give no table.
  SeededRow plain{"#1", full.seeds, {}, {}};
  EXPECT_TRUE(rule_difference_table({plain, plain}, rule_differences({plain, plain}, options, 1), 1).empty());
}

}  // namespace
}  // namespace toi::eval
