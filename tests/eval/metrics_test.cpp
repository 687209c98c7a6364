// Metrics against values computed by hand (and, where noted, scikit-learn's conventions).
#include "eval/metrics.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "core/error.h"

namespace toi::eval {
namespace {

TEST(AveragePrecision, FourItemRankingWrittenOut) {
  // Ranked: 0.9 (pos) P=1 R=1/2; 0.8 (neg) P=1/2 R=1/2; 0.7 (pos) P=2/3 R=1; 0.1 (neg) P=1/2 R=1.
  // AP = (1/2 - 0) * 1 + 0 * 1/2 + (1 - 1/2) * 2/3 + 0 = (1 + 2/3) / 2.
  EXPECT_NEAR(average_precision({0.9, 0.8, 0.7, 0.1}, {1, 0, 1, 0}), (1.0 + 2.0 / 3.0) / 2.0,
              1e-12);
}

TEST(AveragePrecision, OrderOfInputDoesNotMatter) {
  EXPECT_NEAR(average_precision({0.1, 0.7, 0.9, 0.8}, {0, 1, 1, 0}), (1.0 + 2.0 / 3.0) / 2.0,
              1e-12);
}

TEST(AveragePrecision, PerfectAndReversedRanking) {
  EXPECT_DOUBLE_EQ(average_precision({0.9, 0.8, 0.2, 0.1}, {1, 1, 0, 0}), 1.0);
  // Positives last: 0.9 neg, 0.8 neg, 0.2 pos P=1/3 R=1/2, 0.1 pos P=2/4 R=1.
  EXPECT_NEAR(average_precision({0.9, 0.8, 0.2, 0.1}, {0, 0, 1, 1}), 0.5 / 3.0 + 0.5 * 0.5,
              1e-12);
}

TEST(AveragePrecision, TiesFormOneThreshold) {
  // A tie of one positive and one negative: a single threshold with P = 1/2, R = 1.
  EXPECT_DOUBLE_EQ(average_precision({0.5, 0.5}, {1, 0}), 0.5);
  EXPECT_DOUBLE_EQ(average_precision({0.5, 0.5}, {0, 1}), 0.5);
  // 0.9 pos: P=1 R=1/2; tie at 0.5 (pos, neg): P=2/3 R=1; 0.1 neg: R unchanged.
  EXPECT_NEAR(average_precision({0.9, 0.5, 0.5, 0.1}, {1, 1, 0, 0}), 0.5 + 0.5 * 2.0 / 3.0,
              1e-12);
  // All scores equal: AP = share of positives.
  EXPECT_NEAR(average_precision({0.3, 0.3, 0.3, 0.3, 0.3}, {1, 0, 0, 1, 0}), 0.4, 1e-12);
}

TEST(AveragePrecision, AllPositiveIsOne) {
  EXPECT_DOUBLE_EQ(average_precision({0.2, 0.9, 0.4}, {1, 1, 1}), 1.0);
}

TEST(AveragePrecision, AllNegativeIsUndefined) {
  EXPECT_TRUE(std::isnan(average_precision({0.2, 0.9, 0.4}, {0, 0, 0})));
  EXPECT_TRUE(std::isnan(average_precision({}, {})));
  EXPECT_TRUE(pr_curve({0.2, 0.9}, {0, 0}).empty());
}

TEST(AveragePrecision, RejectsBadInputs) {
  EXPECT_THROW(average_precision({0.2, 0.9}, {1}), Error);
  EXPECT_THROW(average_precision({0.2, std::nan("")}, {1, 0}), Error);
  EXPECT_THROW(average_precision({0.2, 0.3}, {1, 2}), Error);
}

TEST(PrCurve, PointsPerDistinctThreshold) {
  const auto c = pr_curve({0.9, 0.8, 0.7, 0.1, 0.8}, {1, 0, 1, 0, 1});
  ASSERT_EQ(c.size(), 5u);  // start + 0.9, 0.8 (tie), 0.7, 0.1
  EXPECT_TRUE(std::isinf(c[0].threshold));
  EXPECT_DOUBLE_EQ(c[0].precision, 1.0);
  EXPECT_DOUBLE_EQ(c[0].recall, 0.0);
  EXPECT_DOUBLE_EQ(c[1].threshold, 0.9);
  EXPECT_DOUBLE_EQ(c[1].precision, 1.0);
  EXPECT_NEAR(c[1].recall, 1.0 / 3.0, 1e-12);
  EXPECT_DOUBLE_EQ(c[2].threshold, 0.8);
  EXPECT_NEAR(c[2].precision, 2.0 / 3.0, 1e-12);
  EXPECT_NEAR(c[2].recall, 2.0 / 3.0, 1e-12);
  EXPECT_DOUBLE_EQ(c[3].threshold, 0.7);
  EXPECT_DOUBLE_EQ(c[3].precision, 0.75);
  EXPECT_DOUBLE_EQ(c[3].recall, 1.0);
  EXPECT_DOUBLE_EQ(c[4].precision, 0.6);
  // AP from the curve: 1/3 * 1 + 1/3 * 2/3 + 1/3 * 3/4.
  EXPECT_NEAR(average_precision({0.9, 0.8, 0.7, 0.1, 0.8}, {1, 0, 1, 0, 1}),
              (1.0 + 2.0 / 3.0 + 0.75) / 3.0, 1e-12);
}

TEST(Confusion, AtThresholdInclusive) {
  // scores >= 0.5 are important: 0.9 (pos) TP, 0.5 (neg) FP, 0.49 (pos) FN, 0.1 (neg) TN.
  const auto c = confusion_at({0.9, 0.5, 0.49, 0.1}, {1, 0, 1, 0}, 0.5);
  EXPECT_EQ(c.tp, 1);
  EXPECT_EQ(c.fp, 1);
  EXPECT_EQ(c.fn, 1);
  EXPECT_EQ(c.tn, 1);
  EXPECT_DOUBLE_EQ(c.precision(), 0.5);
  EXPECT_DOUBLE_EQ(c.recall(), 0.5);
  EXPECT_DOUBLE_EQ(c.f1(), 0.5);
  EXPECT_DOUBLE_EQ(c.accuracy(), 0.5);
}

TEST(Metrics, FourItemExample) {
  // At 0.5: TP = {0.9, 0.7}, FP = {0.8}, TN = {0.1}: P = 2/3, R = 1, F1 = 4/5, Acc = 3/4.
  const auto m = compute_metrics({0.9, 0.8, 0.7, 0.1}, {1, 0, 1, 0}, 0.5);
  EXPECT_EQ(m.objects, 4);
  EXPECT_EQ(m.positives, 2);
  EXPECT_NEAR(m.ap, (1.0 + 2.0 / 3.0) / 2.0, 1e-12);
  EXPECT_NEAR(m.precision, 2.0 / 3.0, 1e-12);
  EXPECT_DOUBLE_EQ(m.recall, 1.0);
  EXPECT_NEAR(m.f1, 0.8, 1e-12);
  EXPECT_DOUBLE_EQ(m.accuracy, 0.75);
}

TEST(Metrics, AllNegativePredictedNegative) {
  // Nothing to find and nothing predicted: F1 undefined, accuracy 1.
  const auto m = compute_metrics({0.1, 0.2}, {0, 0}, 0.5);
  EXPECT_TRUE(std::isnan(m.ap));
  EXPECT_TRUE(std::isnan(m.f1));
  EXPECT_DOUBLE_EQ(m.accuracy, 1.0);
  EXPECT_EQ(format_percent(m.ap), "n/a");
}

TEST(Metrics, AllNegativeWithFalsePositive) {
  const auto m = compute_metrics({0.7, 0.2}, {0, 0}, 0.5);
  EXPECT_DOUBLE_EQ(m.f1, 0.0);
  EXPECT_DOUBLE_EQ(m.accuracy, 0.5);
}

TEST(Metrics, AllPositive) {
  // Every object important, one missed at 0.5: P = 1, R = 2/3, F1 = 4/5, AP = 1.
  const auto m = compute_metrics({0.9, 0.6, 0.3}, {1, 1, 1}, 0.5);
  EXPECT_DOUBLE_EQ(m.ap, 1.0);
  EXPECT_DOUBLE_EQ(m.precision, 1.0);
  EXPECT_NEAR(m.recall, 2.0 / 3.0, 1e-12);
  EXPECT_NEAR(m.f1, 0.8, 1e-12);
  EXPECT_NEAR(m.accuracy, 2.0 / 3.0, 1e-12);
}

TEST(Metrics, PredictsNothingImportant) {
  // The paper's Zhang / Li rows: F1 = 0 when every object is predicted unimportant.
  const auto m = compute_metrics({0.1, 0.2, 0.3}, {1, 0, 0}, 0.5);
  EXPECT_DOUBLE_EQ(m.f1, 0.0);
  EXPECT_TRUE(std::isnan(m.precision));
  EXPECT_NEAR(m.accuracy, 2.0 / 3.0, 1e-12);
}

TEST(FormatPercent, Digits) {
  EXPECT_EQ(format_percent(0.60349), "60.3");
  EXPECT_EQ(format_percent(0.5, 0), "50");
  EXPECT_EQ(format_percent(std::numeric_limits<double>::quiet_NaN()), "n/a");
}

}  // namespace
}  // namespace toi::eval
