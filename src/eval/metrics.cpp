#include "eval/metrics.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <numeric>

#include "core/error.h"

namespace toi::eval {
namespace {


void check_inputs(const std::vector<double>& scores, const std::vector<int>& labels) {
  if (scores.size() != labels.size())
    throw Error("eval::metrics", 0,
                "scores and labels differ in length (" + std::to_string(scores.size()) + " vs " +
                    std::to_string(labels.size()) + ")");
  for (size_t i = 0; i < scores.size(); ++i) {
    if (!std::isfinite(scores[i]))
      throw Error("eval::metrics", 0,
                  "score " + std::to_string(i) + " is not finite (expected a probability)");
    if (labels[i] != 0 && labels[i] != 1)
      throw Error("eval::metrics", 0,
                  "label " + std::to_string(i) + " is " + std::to_string(labels[i]) +
                      " (expected 0 or 1)");
  }
}

double ratio(int64_t num, int64_t den) {
  return den == 0 ? kNaN : static_cast<double>(num) / static_cast<double>(den);
}

}  // namespace

std::vector<PrPoint> pr_curve(const std::vector<double>& scores, const std::vector<int>& labels) {
  check_inputs(scores, labels);
  const int64_t positives = std::count(labels.begin(), labels.end(), 1);
  if (positives == 0) return {};
  std::vector<size_t> order(scores.size());
  std::iota(order.begin(), order.end(), size_t{0});
  // Descending score; the order inside a tie does not matter (a tie is one threshold).
  std::stable_sort(order.begin(), order.end(),
                   [&](size_t a, size_t b) { return scores[a] > scores[b]; });
  std::vector<PrPoint> curve;
  curve.push_back({std::numeric_limits<double>::infinity(), 1.0, 0.0});
  int64_t tp = 0, fp = 0;
  for (size_t i = 0; i < order.size(); ++i) {
    if (labels[order[i]] == 1)
      ++tp;
    else
      ++fp;
    const bool last_of_tie =
        i + 1 == order.size() || scores[order[i + 1]] != scores[order[i]];
    if (last_of_tie)
      curve.push_back({scores[order[i]], static_cast<double>(tp) / static_cast<double>(tp + fp),
                       static_cast<double>(tp) / static_cast<double>(positives)});
  }
  return curve;
}

double average_precision(const std::vector<double>& scores, const std::vector<int>& labels) {
  const auto curve = pr_curve(scores, labels);
  if (curve.empty()) return kNaN;
  double ap = 0;
  for (size_t k = 1; k < curve.size(); ++k)
    ap += (curve[k].recall - curve[k - 1].recall) * curve[k].precision;
  return ap;
}

double Confusion::precision() const { return ratio(tp, tp + fp); }
double Confusion::recall() const { return ratio(tp, tp + fn); }
double Confusion::f1() const { return ratio(2 * tp, 2 * tp + fp + fn); }
double Confusion::accuracy() const { return ratio(tp + tn, total()); }

Confusion confusion_at(const std::vector<double>& scores, const std::vector<int>& labels,
                       double threshold) {
  check_inputs(scores, labels);
  Confusion c;
  for (size_t i = 0; i < scores.size(); ++i) {
    const bool predicted = scores[i] >= threshold;
    if (labels[i] == 1)
      (predicted ? c.tp : c.fn) += 1;
    else
      (predicted ? c.fp : c.tn) += 1;
  }
  return c;
}

Metrics compute_metrics(const std::vector<double>& scores, const std::vector<int>& labels,
                        double threshold) {
  Metrics m;
  m.confusion = confusion_at(scores, labels, threshold);
  m.objects = m.confusion.total();
  m.positives = m.confusion.tp + m.confusion.fn;
  m.ap = average_precision(scores, labels);
  m.f1 = m.confusion.f1();
  m.accuracy = m.confusion.accuracy();
  m.precision = m.confusion.precision();
  m.recall = m.confusion.recall();
  return m;
}

std::string format_percent(double v, int digits) {
  if (std::isnan(v)) return "n/a";
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", digits, 100.0 * v);
  return buf;
}

}  // namespace toi::eval
