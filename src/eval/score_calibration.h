#pragma once
// Calibrated probabilities (eval.calibration): a strictly increasing map from a model's score to
// the probability that the object is important, fitted on (score, label) pairs, so that a
// calibrated score of 0.8 means "important 8 times in 10". Strictly increasing: the map keeps the
// ranking, ties included, so AP and the PR curve are those of the model's own scores.
//   platt     p = sigmoid(a logit(s) + b), a > 0: a logistic regression on logit(s), fitted by
//             Newton's method on Platt's smoothed targets (positives (N+ + 1) / (N+ + 2),
//             negatives 1 / (N- + 2)); when the best slope is not positive (a score that ranks
//             no better than chance) a = kPlattMinSlope and only b is fitted.
//   isotonic  pool-adjacent-violators over the scores sorted ascending (equal scores one
//             block; adjacent blocks pooled while a block's fraction important is not below the
//             next one's), giving knots (mean score, fraction important) strictly increasing in
//             both; the fractions are squeezed affinely into [kIsotonicMargin,
//             1 - kIsotonicMargin]; between knots the map is linear, beyond the end knots its
//             log-odds go on with slope kIsotonicTailSlope per unit of score (so the outputs
//             stay inside (0, 1) and the map stays strictly increasing everywhere).
// The fitted map is saved as JSON: {"format": "toi-score-calibration", "version": 1, "method",
// "objects", "positives", and "a", "b" (platt) or "scores", "probabilities" (the isotonic knots)}.
// Also the expected calibration error and the reliability diagram's bins. No LibTorch, no OpenCV.
#include <cstdint>
#include <string>
#include <vector>

#include "eval/metrics.h"

namespace toi::eval {

inline constexpr double kPlattMinSlope = 1e-3;
inline constexpr double kIsotonicMargin = 1e-3;
inline constexpr double kIsotonicTailSlope = 0.1;  // log-odds per unit of score beyond the end knots
inline constexpr int kCalibrationBins = 15;        // equal-width bins over [0, 1] (ECE, reliability)

struct ScoreCalibration {
  std::string method;                 // platt | isotonic
  double a = 1, b = 0;                // platt: p = sigmoid(a logit(s) + b)
  std::vector<double> knot_scores;    // isotonic: [K] strictly increasing mean scores
  std::vector<double> knot_probabilities;  // isotonic: [K] strictly increasing, inside (0, 1)
  int64_t objects = 0, positives = 0;      // what it was fitted on

  // The calibrated probability of `score`: platt maps [0, 1] onto [0, 1] (a score outside is
  // clamped first), isotonic any real into (0, 1). NaN stays NaN.
  double apply(double score) const;
};

// One block of pool-adjacent-violators: a run of the sorted scores.
struct PavBlock {
  double mean_score = 0;
  double mean_label = 0;  // fraction important
  int64_t count = 0;
};

// The blocks of PAV on (scores, labels) [n], ascending in score; throws toi::Error when empty or
// the sizes differ.
std::vector<PavBlock> pool_adjacent_violators(const std::vector<double>& scores, const std::vector<int>& labels);

// The maps fitted on scores, labels [n] (labels in {0, 1}); throw toi::Error when there are no
// objects, or (platt) only one class.
ScoreCalibration fit_platt(const std::vector<double>& scores, const std::vector<int>& labels);
ScoreCalibration fit_isotonic(const std::vector<double>& scores, const std::vector<int>& labels);
// method: platt | isotonic (anything else is a toi::Error).
ScoreCalibration fit_calibration(const std::string& method, const std::vector<double>& scores,
                                 const std::vector<int>& labels);

// The JSON text above, and back; parse throws toi::Error(origin, 0, ...) on anything but a
// well-formed map (not JSON, another format, an unknown method, a slope <= 0, knots that do not
// increase strictly or leave (0, 1)).
std::string calibration_json(const ScoreCalibration& calibration);
ScoreCalibration parse_calibration_json(const std::string& text, const std::string& origin);

// One bin of the reliability diagram: scores in [lo, hi) (the last bin includes 1).
struct ReliabilityBin {
  double lo = 0, hi = 0;
  int64_t count = 0;
  double mean_score = 0;           // NaN when empty
  double fraction_important = 0;   // NaN when empty
};

// kCalibrationBins equal-width bins over [0, 1] (scores outside are put in the end bins).
std::vector<ReliabilityBin> reliability_bins(const std::vector<double>& scores, const std::vector<int>& labels,
                                             int bins = kCalibrationBins);

// ECE = sum over bins of count / n * |fraction important - mean score|; NaN without objects.
double expected_calibration_error(const std::vector<double>& scores, const std::vector<int>& labels,
                                  int bins = kCalibrationBins);

// How calibrated a run's scores are (`toi eval`): the scores it gives and, when a calibration
// mapped them, the model's own scores before it.
struct CalibrationReport {
  std::string method = "none";     // the run's eval.calibration
  double ece = kNaN;               // of the scores given (calibrated unless method is none)
  double ece_uncalibrated = kNaN;  // of the scores before the calibration (method != none)
  std::vector<ReliabilityBin> bins, bins_uncalibrated;  // [kCalibrationBins]; the latter empty for none
};

// scores, labels [n]; uncalibrated [n], or empty when method is none.
CalibrationReport calibration_report(const std::string& method, const std::vector<double>& scores,
                                     const std::vector<double>& uncalibrated, const std::vector<int>& labels);

// report.md's "Calibration" section: the ECE (before and after) and the bins as a table; `png`
// is the reliability diagram beside the report (empty: none).
std::string calibration_markdown(const CalibrationReport& report, const std::string& png);

}  // namespace toi::eval
