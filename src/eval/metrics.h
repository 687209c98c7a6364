#pragma once
// Metrics of object importance (DESIGN.md "Training and metrics"): average precision (area under
// the precision-recall curve with step interpolation, exactly as scikit-learn's
// average_precision_score), and precision, recall, F1 and accuracy at a threshold.
// Standard library only.
//
// Conventions where a metric is undefined (reported as "n/a" by format_percent):
//   - AP with no positive object is NaN (recall has no denominator; scikit-learn warns and
//     returns a meaningless value there).
//   - precision with no predicted positive, recall with no positive, F1 when there is neither a
//     positive nor a predicted positive (2TP + FP + FN = 0), accuracy of zero objects: NaN.
//   - F1 with positives (or predicted positives) but TP = 0 is 0, as scikit-learn.
// Scores that are NaN are rejected (toi::Error): a model that emits NaN must not be scored.
#include <limits>
#include <cstdint>
#include <string>
#include <vector>

namespace toi::eval {

// The value of a metric that is undefined (no positives, no objects).
inline constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// One point of the precision-recall curve: at `threshold`, objects with score >= threshold are
// predicted important.
struct PrPoint {
  double threshold = 0;
  double precision = 0;
  double recall = 0;
};

// The curve at every distinct score, thresholds descending (recall non-decreasing), preceded
// by the conventional start point (threshold +inf, precision 1, recall 0). Empty when there is
// no positive (recall undefined). scores, labels: [n], labels in {0, 1}.
std::vector<PrPoint> pr_curve(const std::vector<double>& scores, const std::vector<int>& labels);

// AP = sum_k (R_k - R_{k-1}) P_k over the distinct thresholds, descending, R_0 = 0.
// Tied scores form one threshold (no optimistic ordering within a tie). NaN without positives.
double average_precision(const std::vector<double>& scores, const std::vector<int>& labels);

// Confusion counts at a threshold: predicted important when score >= threshold.
struct Confusion {
  int64_t tp = 0, fp = 0, tn = 0, fn = 0;
  int64_t total() const { return tp + fp + tn + fn; }
  double precision() const;  // TP / (TP + FP); NaN when nothing is predicted important
  double recall() const;     // TP / (TP + FN); NaN without positives
  double f1() const;         // 2TP / (2TP + FP + FN); NaN when that denominator is 0
  double accuracy() const;   // (TP + TN) / total; NaN for zero objects
};
Confusion confusion_at(const std::vector<double>& scores, const std::vector<int>& labels,
                       double threshold);

// Every metric of one set of objects.
struct Metrics {
  int64_t objects = 0;    // scored objects
  int64_t positives = 0;  // of which labelled important
  double ap = 0;          // [0, 1] or NaN
  double f1 = 0;          // at the threshold, [0, 1] or NaN
  double accuracy = 0;    // at the threshold, [0, 1] or NaN
  double precision = 0;   // at the threshold
  double recall = 0;      // at the threshold
  Confusion confusion;
};
Metrics compute_metrics(const std::vector<double>& scores, const std::vector<int>& labels,
                        double threshold);

// A confidence interval (eval/bootstrap.h computes them by resampling drives).
struct Interval {
  double lo = 0, hi = 0;  // NaN, NaN when undefined (no drive, or no resample with a positive)
  int resamples = 0;      // resamples whose statistic was defined (a resample without any
                          // positive has no AP and is left out)
};

// 100 * v with `digits` decimals ("60.3"), or "n/a" for NaN.
std::string format_percent(double v, int digits = 1);

}  // namespace toi::eval
