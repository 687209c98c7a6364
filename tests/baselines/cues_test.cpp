// Reasons of box-feature scores: every column in one cue group, TreeSHAP contributions summing
// to XGBoost's margin exactly, and the group Shapley values' defining properties (efficiency,
// a group the scorer ignores gets 0, an additive scorer gets its own terms back).
#include <gtest/gtest.h>

#include <cmath>

#include "baselines/cues.h"
#include "baselines/xgboost_model.h"
#include "core/error.h"
#include "toy_data.h"

namespace toi::baselines {
namespace {

int column(const FeatureTable& t, const std::string& name) {
  for (size_t c = 0; c < t.names.size(); ++c)
    if (t.names[c] == name) return static_cast<int>(c);
  return -1;
}

double sigmoid(double z) { return 1.0 / (1.0 + std::exp(-z)); }

// Rows with random values in every column of the box set, and a yaw rate each.
FeatureTable random_rows(int rows, uint64_t seed, std::vector<double>& yaw) {
  FeatureTable t = test::empty_table();
  test::ToyRandom r(seed);
  yaw.clear();
  for (int i = 0; i < rows; ++i) {
    for (size_t c = 0; c < t.names.size(); ++c) t.x.push_back(r.next());
    t.labels.push_back(0);
    yaw.push_back(10.0 * r.next() - 5.0);
  }
  return t;
}

TEST(Cues, EveryBoxFeatureBelongsToOneGroup) {
  const auto groups = cues_of_columns(feature_names("box", BaselineConfig{}));
  ASSERT_EQ(groups.size(), 28u);
  std::vector<int> used(cue_names().size(), 0);
  for (int g : groups) {
    ASSERT_GE(g, 0);
    ASSERT_LT(g, static_cast<int>(cue_names().size()));
    ++used[static_cast<size_t>(g)];
  }
  for (size_t g = 0; g < used.size(); ++g) EXPECT_GT(used[g], 0) << cue_names()[g];
  EXPECT_EQ(cue_names()[kTurnCue], "turn");
  EXPECT_THROW(cues_of_columns({"cx", "height@0"}), Error);
}

TEST(Cues, TreeContributionsPlusBiasAreTheMarginExactly) {
  BaselineConfig config;
  config.xgb_trees = 40;
  config.xgb_depth = 3;
  config.threads = 1;
  XgboostModel m(config);
  m.fit(test::threshold_table(400, 3));
  const FeatureTable x = test::threshold_table(50, 4);
  const std::vector<float> contribs = m.margin_contributions(x);
  ASSERT_EQ(contribs.size(), 50u * 29u);
  const auto scores = m.score(x);
  const auto grouped = grouped_contributions(contribs, x.rows(), x.names);
  for (int64_t i = 0; i < x.rows(); ++i) {
    double margin = 0;
    for (int c = 0; c < 29; ++c) margin += contribs[static_cast<size_t>(i * 29 + c)];
    EXPECT_NEAR(sigmoid(margin), scores[static_cast<size_t>(i)], 1e-6);
    EXPECT_NEAR(grouped[static_cast<size_t>(i)].total(), margin, 1e-5);  // float sums regrouped
  }
  // The label is cx > 0.5: the important rows owe their score to the path group.
  int agree = 0, important = 0;
  for (int64_t i = 0; i < x.rows(); ++i)
    if (x.labels[static_cast<size_t>(i)] == 1) {
      ++important;
      agree += top_cue(grouped[static_cast<size_t>(i)]) == "path";
    }
  EXPECT_EQ(agree, important);
  EXPECT_THROW(grouped_contributions(contribs, x.rows() + 1, x.names), Error);
}

TEST(Cues, ShapleyOfAnAdditiveScorerIsItsOwnTerms) {
  std::vector<double> yaw;
  const FeatureTable rows = random_rows(9, 7, yaw);
  const CueReference ref = cue_reference(random_rows(40, 8, yaw = {}), std::vector<double>(40, 0.5));
  const int h = column(rows, "h"), dcx = column(rows, "dcx"), age = column(rows, "age");
  // logit = 3 h - 2 dcx + 0.5 age + 0.25 yaw: each group's value is its own term's change.
  const RowScorer additive = [&](const FeatureTable& t, const std::vector<double>& y) {
    std::vector<double> s;
    for (int64_t i = 0; i < t.rows(); ++i)
      s.push_back(sigmoid(3.0 * t.row(i)[h] - 2.0 * t.row(i)[dcx] + 0.5 * t.row(i)[age] + 0.25 * y[static_cast<size_t>(i)]));
    return s;
  };
  random_rows(9, 7, yaw);
  const auto a = cue_shapley(rows, yaw, ref, additive, 4);
  ASSERT_EQ(a.size(), 9u);
  for (size_t i = 0; i < a.size(); ++i) {
    const float* x = rows.row(static_cast<int64_t>(i));
    const auto mean = [&](int c) { return static_cast<double>(static_cast<float>(ref.means[static_cast<size_t>(c)])); };  // as the rows hold it
    EXPECT_NEAR(a[i].cues[0], 3 * (double(x[h]) - mean(h)), 1e-9);        // distance
    EXPECT_NEAR(a[i].cues[3], -2 * (double(x[dcx]) - mean(dcx)), 1e-9);   // lateral
    EXPECT_NEAR(a[i].cues[5], 0.5 * (double(x[age]) - mean(age)), 1e-9);  // age
    EXPECT_NEAR(a[i].cues[kTurnCue], 0.25 * (yaw[i] - ref.yaw_rate_deg_s), 1e-9);
    EXPECT_NEAR(a[i].cues[1], 0.0, 1e-12);  // path: not read
  }
}

TEST(Cues, ShapleyValuesAddUpToTheScoreAgainstTheReference) {
  std::vector<double> yaw, ref_yaw;
  const FeatureTable ref_rows = random_rows(30, 2, ref_yaw);
  const CueReference ref = cue_reference(ref_rows, ref_yaw);
  const FeatureTable rows = random_rows(20, 5, yaw);
  const int cx = column(rows, "cx"), h = column(rows, "h"), dh = column(rows, "dh");
  // Interactions: path x distance, closing x turn.
  const RowScorer scorer = [&](const FeatureTable& t, const std::vector<double>& y) {
    std::vector<double> s;
    for (int64_t i = 0; i < t.rows(); ++i)
      s.push_back(sigmoid(4.0 * t.row(i)[cx] * t.row(i)[h] - t.row(i)[dh] * y[static_cast<size_t>(i)]));
    return s;
  };
  const auto a = cue_shapley(rows, yaw, ref, scorer);
  const auto direct = scorer(rows, yaw);
  FeatureTable reference_row = test::empty_table();
  for (double m : ref.means) reference_row.x.push_back(static_cast<float>(m));
  reference_row.labels = {0};
  const double bias = logit(scorer(reference_row, {ref.yaw_rate_deg_s})[0]);
  for (size_t i = 0; i < a.size(); ++i) {
    EXPECT_NEAR(a[i].bias, bias, 1e-6);
    EXPECT_NEAR(a[i].total(), logit(direct[i]), 1e-9);
    for (int g : {5, 6}) EXPECT_NEAR(a[i].cues[static_cast<size_t>(g)], 0.0, 1e-12);  // age, scene: not read
  }
  EXPECT_THROW(cue_shapley(rows, {1.0}, ref, scorer), Error);
}

TEST(Cues, TopCueIsTheLargestPositiveGroup) {
  CueAttribution a;
  a.cues = {0.1, -2.0, 0.4, 0.0, 0.3, 0.0, 0.0};
  EXPECT_EQ(top_cue(a), "closing");
  a.cues = {-0.1, -2.0, 0.0, 0.0, 0.0, 0.0, 0.0};
  EXPECT_EQ(top_cue(a), "");
  EXPECT_THROW(cue_reference(test::empty_table(), {}), Error);
}

}  // namespace
}  // namespace toi::baselines
