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

}  // namespace
}  // namespace toi::eval
