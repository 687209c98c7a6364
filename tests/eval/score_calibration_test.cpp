// Score calibration (src/eval/score_calibration.h): PAV and ECE by hand, Platt on data of known
// parameters, the maps strictly increasing (AP exactly unchanged), the JSON file and its errors.
#include "eval/score_calibration.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "core/error.h"
#include "eval/metrics.h"

namespace toi::eval {
namespace {

constexpr double m = kIsotonicMargin;

TEST(PoolAdjacentViolators, HandExample) {
  // Sorted: 0.1 (0), 0.2 (1), 0.3 (0), 0.4 (0), 0.5 (1), 0.6 (1).
  // 0.2 (1) then 0.3 (0) violate: pooled to 1/2; then 0.4 (0) violates it: {0.2, 0.3, 0.4} = 1/3;
  // 0.5 (1) and 0.6 (1) are equal, pooled too: 2/2. Blocks: (0.1, 0), (0.3, 1/3), (0.55, 1).
  const auto blocks = pool_adjacent_violators({0.4, 0.1, 0.6, 0.3, 0.5, 0.2}, {0, 0, 1, 0, 1, 1});
  ASSERT_EQ(blocks.size(), 3u);
  EXPECT_DOUBLE_EQ(blocks[0].mean_score, 0.1);
  EXPECT_DOUBLE_EQ(blocks[0].mean_label, 0.0);
  EXPECT_EQ(blocks[0].count, 1);
  EXPECT_NEAR(blocks[1].mean_score, 0.3, 1e-15);
  EXPECT_NEAR(blocks[1].mean_label, 1.0 / 3.0, 1e-15);
  EXPECT_EQ(blocks[1].count, 3);
  EXPECT_NEAR(blocks[2].mean_score, 0.55, 1e-15);
  EXPECT_DOUBLE_EQ(blocks[2].mean_label, 1.0);
  EXPECT_EQ(blocks[2].count, 2);
  // Equal scores are one block from the start.
  const auto tie = pool_adjacent_violators({0.5, 0.5, 0.5}, {1, 0, 0});
  ASSERT_EQ(tie.size(), 1u);
  EXPECT_NEAR(tie[0].mean_label, 1.0 / 3.0, 1e-15);
  EXPECT_THROW(pool_adjacent_violators({}, {}), Error);
  EXPECT_THROW(pool_adjacent_violators({0.1}, {0, 1}), Error);
}

TEST(IsotonicCalibration, KnotsLinearBetweenAndLogOddsTailsBeyond) {
  const auto c = fit_isotonic({0.4, 0.1, 0.6, 0.3, 0.5, 0.2}, {0, 0, 1, 0, 1, 1});
  ASSERT_EQ(c.knot_scores.size(), 3u);
  const double y1 = m + (1 - 2 * m) / 3.0;
  EXPECT_DOUBLE_EQ(c.knot_probabilities[0], m);
  EXPECT_NEAR(c.knot_probabilities[1], y1, 1e-15);
  EXPECT_DOUBLE_EQ(c.knot_probabilities[2], 1 - m);
  EXPECT_EQ(c.objects, 6);
  EXPECT_EQ(c.positives, 3);
  EXPECT_DOUBLE_EQ(c.apply(0.1), m);
  EXPECT_NEAR(c.apply(0.2), (m + y1) / 2, 1e-15);  // halfway between the first two knots
  EXPECT_DOUBLE_EQ(c.apply(0.55), 1 - m);
  // Beyond the end knots the log-odds go on at kIsotonicTailSlope per unit of score.
  const auto logit = [](double p) { return std::log(p / (1 - p)); };
  EXPECT_NEAR(logit(c.apply(0.0)), logit(m) - kIsotonicTailSlope * 0.1, 1e-9);
  EXPECT_NEAR(logit(c.apply(1.0)), logit(1 - m) + kIsotonicTailSlope * 0.45, 1e-9);
  EXPECT_GT(c.apply(0.0), 0.0);
  EXPECT_LT(c.apply(1.0), 1.0);
  EXPECT_THROW(fit_isotonic({0.1, 0.2}, {0, 0}), Error);  // one class
}

// n objects: score uniform in (0, 1), important with probability sigmoid(a logit(s) + b).
void synthetic(int n, double a, double b, uint32_t seed, std::vector<double>& scores, std::vector<int>& labels) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> uniform(0.0, 1.0);
  for (int i = 0; i < n; ++i) {
    const double s = 0.005 + 0.99 * uniform(rng);
    const double p = 1 / (1 + std::exp(-(a * std::log(s / (1 - s)) + b)));
    scores.push_back(s);
    labels.push_back(uniform(rng) < p ? 1 : 0);
  }
}

TEST(PlattCalibration, RecoversKnownParameters) {
  std::vector<double> scores;
  std::vector<int> labels;
  synthetic(40000, 0.6, -0.8, 7, scores, labels);  // an over-confident model with a bias
  const auto c = fit_platt(scores, labels);
  EXPECT_EQ(c.method, "platt");
  EXPECT_NEAR(c.a, 0.6, 0.03);
  EXPECT_NEAR(c.b, -0.8, 0.05);
  EXPECT_EQ(c.objects, 40000);
  // And the map makes them calibrated.
  std::vector<double> mapped;
  for (double s : scores) mapped.push_back(c.apply(s));
  EXPECT_LT(expected_calibration_error(mapped, labels), 0.02);
  EXPECT_GT(expected_calibration_error(scores, labels), 0.1);
  EXPECT_THROW(fit_platt({0.2, 0.3}, {1, 1}), Error);
}

TEST(PlattCalibration, AScoreThatRanksBackwardsKeepsTheLeastSlope) {
  std::vector<double> scores;
  std::vector<int> labels;
  synthetic(2000, -1.0, 0.0, 3, scores, labels);
  const auto c = fit_platt(scores, labels);
  EXPECT_DOUBLE_EQ(c.a, kPlattMinSlope);
  EXPECT_LT(c.apply(0.2), c.apply(0.8));
}

// Scores in [0, 1], some tied, with their extremes; labels loosely following them.
void random_scores(uint32_t seed, std::vector<double>& scores, std::vector<int>& labels) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> uniform(0.0, 1.0);
  for (int i = 0; i < 3000; ++i) {
    double s = uniform(rng);
    if (i % 3 == 0) s = std::round(s * 50) / 50;  // ties
    scores.push_back(s);
    labels.push_back(uniform(rng) < 0.2 + 0.6 * s * s ? 1 : 0);
  }
  for (double s : {0.0, 1e-12, 1.0 - 1e-12, 1.0}) {
    scores.push_back(s);
    labels.push_back(s > 0.5);
  }
}

TEST(ScoreCalibration, BothMapsAreStrictlyIncreasingAndLeaveTheApExactlyUnchanged) {
  for (const char* method : {"platt", "isotonic"})
    for (uint32_t seed : {1u, 2u, 3u}) {
      std::vector<double> scores, fit_scores;
      std::vector<int> labels, fit_labels;
      random_scores(seed, fit_scores, fit_labels);
      random_scores(seed + 100, scores, labels);  // applied to other scores than it was fitted on
      const auto c = fit_calibration(method, fit_scores, fit_labels);
      std::vector<double> mapped;
      for (double s : scores) mapped.push_back(c.apply(s));
      EXPECT_EQ(average_precision(mapped, labels), average_precision(scores, labels)) << method << " " << seed;
      // Strictly increasing over a fine grid (isotonic: beyond [0, 1] too; Platt's scores are
      // probabilities, 0 and 1 map to 0 and 1) and at pairs of distinct scores.
      const bool isotonic = std::string(method) == "isotonic";
      const double lo = isotonic ? -0.5 : 0.0, span = isotonic ? 2.0 : 1.0;
      double previous = c.apply(lo);
      for (int i = 1; i <= 20000; ++i) {
        const double v = c.apply(lo + span * i / 20000);
        ASSERT_GT(v, previous) << method << " at " << (lo + span * i / 20000);
        previous = v;
      }
      for (size_t i = 0; i < scores.size(); ++i) {
        const size_t j = (i * 7919 + 13) % scores.size();
        if (scores[i] < scores[j]) ASSERT_LT(mapped[i], mapped[j]) << method;
      }
      if (isotonic)
        for (double v : mapped) ASSERT_TRUE(v > 0 && v < 1) << v;
    }
}

TEST(ExpectedCalibrationError, HandExample) {
  // 15 bins: 0.05 -> bin 0, 0.5 -> bin 7, 0.95 and 1.0 -> bin 14.
  // bin 0: mean score 0.05, fraction 1/2 -> 2/6 * 0.45; bin 7: 0.5 vs 0 -> 1/6 * 0.5;
  // bin 14: mean score (0.95 + 0.95 + 1) / 3, fraction 1 -> 3/6 * (1 - 2.9 / 3).
  const std::vector<double> scores{0.05, 0.05, 0.5, 0.95, 0.95, 1.0};
  const std::vector<int> labels{0, 1, 0, 1, 1, 1};
  const double expected = 2.0 / 6 * 0.45 + 1.0 / 6 * 0.5 + 3.0 / 6 * (1 - 2.9 / 3);
  EXPECT_NEAR(expected_calibration_error(scores, labels), expected, 1e-12);
  const auto bins = reliability_bins(scores, labels);
  ASSERT_EQ(bins.size(), 15u);
  EXPECT_EQ(bins[0].count, 2);
  EXPECT_DOUBLE_EQ(bins[0].fraction_important, 0.5);
  EXPECT_EQ(bins[7].count, 1);
  EXPECT_EQ(bins[14].count, 3);
  EXPECT_NEAR(bins[14].mean_score, 2.9 / 3, 1e-12);
  EXPECT_DOUBLE_EQ(bins[14].hi, 1.0);
  EXPECT_EQ(bins[3].count, 0);
  EXPECT_TRUE(std::isnan(bins[3].mean_score));
  EXPECT_TRUE(std::isnan(expected_calibration_error({}, {})));
  // Perfectly calibrated bins: ECE 0.
  EXPECT_DOUBLE_EQ(expected_calibration_error({0.5, 0.5}, {1, 0}), 0.0);
}

TEST(ScoreCalibrationFile, JsonRoundTripIsExact) {
  std::vector<double> scores;
  std::vector<int> labels;
  random_scores(5, scores, labels);
  for (const char* method : {"platt", "isotonic"}) {
    const auto c = fit_calibration(method, scores, labels);
    const auto back = parse_calibration_json(calibration_json(c), "RUN/score_calibration.json");
    EXPECT_EQ(back.method, c.method);
    EXPECT_EQ(back.a, c.a);
    EXPECT_EQ(back.b, c.b);
    EXPECT_EQ(back.knot_scores, c.knot_scores);
    EXPECT_EQ(back.knot_probabilities, c.knot_probabilities);
    EXPECT_EQ(back.objects, c.objects);
    EXPECT_EQ(back.positives, c.positives);
    for (double s : {0.0, 0.13, 0.5, 0.77, 1.0}) EXPECT_EQ(back.apply(s), c.apply(s)) << method;
  }
}

// The message of the toi::Error that parsing `text` throws.
std::string parse_error(const std::string& text) {
  try {
    parse_calibration_json(text, "RUN/score_calibration.json");
  } catch (const Error& e) {
    EXPECT_EQ(e.file(), "RUN/score_calibration.json");
    return e.what();
  }
  ADD_FAILURE() << "no error for: " << text;
  return "";
}

TEST(ScoreCalibrationFile, BadFilesAreClearErrorsNamingTheFile) {
  const std::string head = R"({"format": "toi-score-calibration", "version": 1, )";
  EXPECT_NE(parse_error("not json").find("not JSON"), std::string::npos);
  EXPECT_NE(parse_error(R"({"format": "toi-ensemble", "version": 1})").find("toi-score-calibration"),
            std::string::npos);
  const std::string method = parse_error(head + R"("method": "spline"})");
  EXPECT_NE(method.find("RUN/score_calibration.json: \"method\": expected platt or isotonic, got 'spline'"),
            std::string::npos)
      << method;
  EXPECT_NE(parse_error(head + R"("method": "platt", "a": -1, "b": 0})").find("slope"), std::string::npos);
  EXPECT_NE(parse_error(head + R"("method": "platt", "b": 0})").find("\"a\""), std::string::npos);
  EXPECT_NE(parse_error(head + R"("method": "isotonic", "scores": [0.2, 0.1], "probabilities": [0.1, 0.2]})")
                .find("increase strictly"),
            std::string::npos);
  EXPECT_NE(parse_error(head + R"("method": "isotonic", "scores": [0.1, 0.2], "probabilities": [0, 0.2]})")
                .find("outside (0, 1)"),
            std::string::npos);
  EXPECT_NE(parse_error(head + R"("method": "isotonic", "scores": [0.1], "probabilities": [0.1, 0.2]})")
                .find("as many"),
            std::string::npos);
  EXPECT_THROW(fit_calibration("spline", {0.1, 0.9}, {0, 1}), Error);
}

TEST(CalibrationReport, MarkdownHasEveryBinAndBothSides) {
  const auto r = calibration_report("isotonic", {0.1, 0.9}, {0.2, 0.7}, {0, 1});
  EXPECT_NEAR(r.ece, 0.1, 1e-12);
  EXPECT_NEAR(r.ece_uncalibrated, 0.25, 1e-12);
  const std::string md = calibration_markdown(r, "reliability.png");
  EXPECT_NE(md.find("## Calibration"), std::string::npos);
  EXPECT_NE(md.find("fraction important before"), std::string::npos);
  EXPECT_NE(md.find("[0.933, 1.000]"), std::string::npos);
  EXPECT_NE(md.find("![reliability diagram](reliability.png)"), std::string::npos);
  const auto none = calibration_report("none", {0.1, 0.9}, {}, {0, 1});
  EXPECT_TRUE(std::isnan(none.ece_uncalibrated));
  EXPECT_EQ(calibration_markdown(none, "").find("before"), std::string::npos);
}

}  // namespace
}  // namespace toi::eval
