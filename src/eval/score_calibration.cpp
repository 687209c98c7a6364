#include "eval/score_calibration.h"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numeric>
#include <sstream>

#include "core/error.h"
#include "eval/metrics.h"
#include "eval/report.h"

namespace toi::eval {
namespace {

constexpr const char* kFormat = "toi-score-calibration";
constexpr int kVersion = 1;
constexpr double kFitClamp = 1e-12;  // scores clamped into [c, 1 - c] for the Platt fit's logits

double sigmoid(double z) {
  if (z >= 0) return 1.0 / (1.0 + std::exp(-z));
  const double e = std::exp(z);
  return e / (1.0 + e);
}

// log(1 + e^z) without overflow.
double softplus(double z) { return z > 0 ? z + std::log1p(std::exp(-z)) : std::log1p(std::exp(z)); }

// logit(s) for s in [0, 1]: -inf at 0, +inf at 1.
double logit(double s) { return std::log(s) - std::log1p(-s); }

void check_pairs(const std::vector<double>& scores, const std::vector<int>& labels, const char* what) {
  if (scores.size() != labels.size())
    throw Error(std::string(what) + ": " + std::to_string(scores.size()) + " scores but " +
                std::to_string(labels.size()) + " labels");
  if (scores.empty()) throw Error(std::string(what) + ": no scored object to fit on");
  for (size_t i = 0; i < scores.size(); ++i) {
    if (!std::isfinite(scores[i])) throw Error(std::string(what) + ": a score is not finite");
    if (labels[i] != 0 && labels[i] != 1) throw Error(std::string(what) + ": labels must be 0 or 1");
  }
}

// Both classes present (a calibration of one class says nothing about the other).
void check_both_classes(const std::vector<int>& labels, const char* what) {
  const int64_t positives = std::accumulate(labels.begin(), labels.end(), int64_t{0});
  if (positives == 0 || positives == static_cast<int64_t>(labels.size()))
    throw Error(std::string(what) + ": the objects to fit on are all of one class (" + std::to_string(positives) +
                " important of " + std::to_string(labels.size()) + "); calibration needs both");
}

// ---- Platt: the logistic loss of sigmoid(a x + b) against the targets t ----
struct PlattData {
  std::vector<double> x, t;  // [n] logit(score), smoothed targets
};

PlattData platt_data(const std::vector<double>& scores, const std::vector<int>& labels) {
  const double positives = std::accumulate(labels.begin(), labels.end(), 0.0);
  const double negatives = static_cast<double>(labels.size()) - positives;
  const double hi = (positives + 1) / (positives + 2), lo = 1 / (negatives + 2);  // Platt's targets
  PlattData d;
  for (size_t i = 0; i < scores.size(); ++i) {
    d.x.push_back(logit(std::clamp(scores[i], kFitClamp, 1 - kFitClamp)));
    d.t.push_back(labels[i] ? hi : lo);
  }
  return d;
}

double platt_loss(const PlattData& d, double a, double b) {
  double loss = 0;
  for (size_t i = 0; i < d.x.size(); ++i) {
    const double z = a * d.x[i] + b;
    loss += softplus(z) - d.t[i] * z;
  }
  return loss;
}

// Newton's method with step halving over (a, b), or over b alone (fix_a).
void platt_newton(const PlattData& d, double& a, double& b, bool fix_a) {
  for (int iter = 0; iter < 100; ++iter) {
    double ga = 0, gb = 0, haa = 1e-12, hab = 0, hbb = 1e-12;
    for (size_t i = 0; i < d.x.size(); ++i) {
      const double p = sigmoid(a * d.x[i] + b), w = p * (1 - p), r = p - d.t[i];
      ga += r * d.x[i], gb += r;
      haa += w * d.x[i] * d.x[i], hab += w * d.x[i], hbb += w;
    }
    double da = 0, db = gb / hbb;
    if (!fix_a) {
      const double det = haa * hbb - hab * hab;
      da = (hbb * ga - hab * gb) / det;
      db = (haa * gb - hab * ga) / det;
    }
    const double before = platt_loss(d, a, b);
    double step = 1;
    while (step > 1e-10 && platt_loss(d, a - step * da, b - step * db) > before) step /= 2;
    a -= step * da, b -= step * db;
    if (std::abs(step * da) + std::abs(step * db) < 1e-12) break;
  }
}

// ---- isotonic ----
// A PAV block being built: sums over a contiguous run of the sorted scores.
struct PavRun {
  double score_sum = 0, min_score = 0, max_score = 0;
  int64_t label_sum = 0, count = 0;
};

// a's fraction important >= b's (exact: integer cross products).
bool not_below(const PavRun& a, const PavRun& b) {
  return static_cast<double>(a.label_sum) * static_cast<double>(b.count) >=
         static_cast<double>(b.label_sum) * static_cast<double>(a.count);
}

PavRun merged(const PavRun& a, const PavRun& b) {
  return {a.score_sum + b.score_sum, std::min(a.min_score, b.min_score), std::max(a.max_score, b.max_score),
          a.label_sum + b.label_sum, a.count + b.count};
}

// Runs of equal scores, ascending.
std::vector<PavRun> tied_runs(const std::vector<double>& scores, const std::vector<int>& labels) {
  std::vector<size_t> order(scores.size());
  std::iota(order.begin(), order.end(), size_t{0});
  std::sort(order.begin(), order.end(), [&](size_t i, size_t j) { return scores[i] < scores[j]; });
  std::vector<PavRun> runs;
  for (size_t i : order) {
    if (runs.empty() || scores[i] != runs.back().max_score) runs.push_back({0, scores[i], scores[i], 0, 0});
    runs.back().score_sum += scores[i];
    runs.back().label_sum += labels[i];
    ++runs.back().count;
  }
  return runs;
}

double tail(double y, double distance) { return sigmoid(logit(y) + kIsotonicTailSlope * distance); }

double apply_isotonic(const ScoreCalibration& c, double s) {
  const auto& x = c.knot_scores;
  const auto& y = c.knot_probabilities;
  if (s < x.front()) return tail(y.front(), s - x.front());
  if (s > x.back()) return tail(y.back(), s - x.back());
  if (s == x.back()) return y.back();
  const size_t k = static_cast<size_t>(std::upper_bound(x.begin(), x.end(), s) - x.begin());  // x[k-1] <= s < x[k]
  return y[k - 1] + (s - x[k - 1]) / (x[k] - x[k - 1]) * (y[k] - y[k - 1]);
}

// ---- JSON ----
double number(const nlohmann::json& j, const char* key, const std::string& origin) {
  if (!j.contains(key) || !j[key].is_number()) throw Error(origin, 0, std::string("expected a number \"") + key + "\"");
  return j[key].get<double>();
}

std::vector<double> numbers(const nlohmann::json& j, const char* key, const std::string& origin) {
  if (!j.contains(key) || !j[key].is_array()) throw Error(origin, 0, std::string("expected an array \"") + key + "\"");
  std::vector<double> out;
  for (const auto& v : j[key]) {
    if (!v.is_number()) throw Error(origin, 0, std::string("\"") + key + "\": expected numbers");
    out.push_back(v.get<double>());
  }
  return out;
}

void check_knots(const ScoreCalibration& c, const std::string& origin) {
  const auto& x = c.knot_scores;
  const auto& y = c.knot_probabilities;
  if (x.empty() || x.size() != y.size())
    throw Error(origin, 0, "isotonic: expected as many \"scores\" as \"probabilities\", at least one");
  for (size_t k = 0; k < x.size(); ++k) {
    if (!std::isfinite(x[k]) || !(y[k] > 0 && y[k] < 1))
      throw Error(origin, 0, "isotonic: knot " + std::to_string(k) + " has a probability outside (0, 1)");
    if (k > 0 && !(x[k] > x[k - 1] && y[k] > y[k - 1]))
      throw Error(origin, 0, "isotonic: the knots must increase strictly (knot " + std::to_string(k) + ")");
  }
}

}  // namespace

double ScoreCalibration::apply(double score) const {
  if (std::isnan(score)) return score;
  if (method == "platt") return sigmoid(a * logit(std::clamp(score, 0.0, 1.0)) + b);
  return apply_isotonic(*this, score);
}

std::vector<PavBlock> pool_adjacent_violators(const std::vector<double>& scores, const std::vector<int>& labels) {
  check_pairs(scores, labels, "isotonic calibration");
  std::vector<PavRun> stack;
  for (const PavRun& r : tied_runs(scores, labels)) {
    stack.push_back(r);
    while (stack.size() >= 2 && not_below(stack[stack.size() - 2], stack.back())) {
      const PavRun last = stack.back();
      stack.pop_back();
      stack.back() = merged(stack.back(), last);
    }
  }
  std::vector<PavBlock> blocks;
  for (const PavRun& r : stack) {
    const double n = static_cast<double>(r.count);
    blocks.push_back({std::clamp(r.score_sum / n, r.min_score, r.max_score), static_cast<double>(r.label_sum) / n,
                      r.count});
  }
  return blocks;
}

ScoreCalibration fit_platt(const std::vector<double>& scores, const std::vector<int>& labels) {
  check_pairs(scores, labels, "Platt calibration");
  check_both_classes(labels, "Platt calibration");
  const PlattData d = platt_data(scores, labels);
  ScoreCalibration c;
  c.method = "platt";
  c.a = 1, c.b = 0;  // the identity map to start from
  platt_newton(d, c.a, c.b, false);
  if (!(c.a >= kPlattMinSlope)) {  // the loss is convex: the best increasing map has the least slope
    c.a = kPlattMinSlope;
    platt_newton(d, c.a, c.b, true);
  }
  c.objects = static_cast<int64_t>(labels.size());
  c.positives = std::accumulate(labels.begin(), labels.end(), int64_t{0});
  return c;
}

ScoreCalibration fit_isotonic(const std::vector<double>& scores, const std::vector<int>& labels) {
  check_pairs(scores, labels, "isotonic calibration");
  check_both_classes(labels, "isotonic calibration");
  ScoreCalibration c;
  c.method = "isotonic";
  for (const PavBlock& b : pool_adjacent_violators(scores, labels)) {
    c.knot_scores.push_back(b.mean_score);
    c.knot_probabilities.push_back(kIsotonicMargin + (1 - 2 * kIsotonicMargin) * b.mean_label);
  }
  c.objects = static_cast<int64_t>(labels.size());
  c.positives = std::accumulate(labels.begin(), labels.end(), int64_t{0});
  return c;
}

ScoreCalibration fit_calibration(const std::string& method, const std::vector<double>& scores,
                                 const std::vector<int>& labels) {
  if (method == "platt") return fit_platt(scores, labels);
  if (method == "isotonic") return fit_isotonic(scores, labels);
  throw Error("eval.calibration: expected platt or isotonic to fit, got '" + method + "'");
}

std::string calibration_json(const ScoreCalibration& c) {
  nlohmann::ordered_json j;
  j["format"] = kFormat;
  j["version"] = kVersion;
  j["method"] = c.method;
  j["objects"] = c.objects;
  j["positives"] = c.positives;
  if (c.method == "platt") {
    j["a"] = c.a;
    j["b"] = c.b;
  } else {
    j["scores"] = c.knot_scores;
    j["probabilities"] = c.knot_probabilities;
  }
  return j.dump(1) + "\n";
}

ScoreCalibration parse_calibration_json(const std::string& text, const std::string& origin) {
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(text);
  } catch (const nlohmann::json::exception& e) {
    throw Error(origin, 0, std::string("not JSON (") + e.what() + "): expected a score calibration");
  }
  if (!j.is_object() || j.value("format", "") != kFormat || j.value("version", 0) != kVersion)
    throw Error(origin, 0, std::string("expected a ") + kFormat + " file of version " + std::to_string(kVersion));
  ScoreCalibration c;
  c.method = j.value("method", "");
  c.objects = j.value("objects", int64_t{0});
  c.positives = j.value("positives", int64_t{0});
  if (c.method == "platt") {
    c.a = number(j, "a", origin);
    c.b = number(j, "b", origin);
    if (!(c.a > 0) || !std::isfinite(c.a) || !std::isfinite(c.b))
      throw Error(origin, 0, "platt: expected a finite slope \"a\" > 0 and a finite \"b\"");
  } else if (c.method == "isotonic") {
    c.knot_scores = numbers(j, "scores", origin);
    c.knot_probabilities = numbers(j, "probabilities", origin);
    check_knots(c, origin);
  } else {
    throw Error(origin, 0, "\"method\": expected platt or isotonic, got '" + c.method + "'");
  }
  return c;
}

std::vector<ReliabilityBin> reliability_bins(const std::vector<double>& scores, const std::vector<int>& labels,
                                             int bins) {
  if (bins < 1) throw Error("reliability_bins: expected at least one bin");
  if (scores.size() != labels.size()) throw Error("reliability_bins: as many scores as labels expected");
  std::vector<ReliabilityBin> out(static_cast<size_t>(bins));
  std::vector<double> score_sum(out.size(), 0), label_sum(out.size(), 0);
  for (size_t i = 0; i < scores.size(); ++i) {
    const int b = std::clamp(static_cast<int>(std::floor(scores[i] * bins)), 0, bins - 1);
    ++out[static_cast<size_t>(b)].count;
    score_sum[static_cast<size_t>(b)] += scores[i];
    label_sum[static_cast<size_t>(b)] += labels[i];
  }
  for (size_t b = 0; b < out.size(); ++b) {
    out[b].lo = static_cast<double>(b) / bins;
    out[b].hi = static_cast<double>(b + 1) / bins;
    const double n = static_cast<double>(out[b].count);
    out[b].mean_score = out[b].count ? score_sum[b] / n : kNaN;
    out[b].fraction_important = out[b].count ? label_sum[b] / n : kNaN;
  }
  return out;
}

double expected_calibration_error(const std::vector<double>& scores, const std::vector<int>& labels, int bins) {
  if (scores.empty()) return kNaN;
  double ece = 0;
  for (const ReliabilityBin& b : reliability_bins(scores, labels, bins))
    if (b.count) ece += static_cast<double>(b.count) * std::abs(b.fraction_important - b.mean_score);
  return ece / static_cast<double>(scores.size());
}

CalibrationReport calibration_report(const std::string& method, const std::vector<double>& scores,
                                     const std::vector<double>& uncalibrated, const std::vector<int>& labels) {
  CalibrationReport r;
  r.method = method;
  r.ece = expected_calibration_error(scores, labels);
  r.bins = reliability_bins(scores, labels);
  if (method == "none") return r;
  r.ece_uncalibrated = expected_calibration_error(uncalibrated, labels);
  r.bins_uncalibrated = reliability_bins(uncalibrated, labels);
  return r;
}

std::string calibration_markdown(const CalibrationReport& r, const std::string& png) {
  const bool calibrated = r.method != "none";
  std::ostringstream md;
  md << "## Calibration\n\n";
  if (calibrated)
    md << "Scores mapped by a " << r.method << " calibration fitted at training on out-of-fold scores of the "
       << "training drives (strictly increasing: the ranking and the AP are the model's own). ECE "
       << format_percent(r.ece) << " % after, " << format_percent(r.ece_uncalibrated) << " % before.\n\n";
  else
    md << "The model's own scores (eval.calibration none). ECE " << format_percent(r.ece) << " %.\n\n";
  md << "ECE: over " << r.bins.size() << " equal-width bins of the score, the share of the objects in a bin times "
     << "|fraction important - mean score|, summed.\n\n";
  const auto cell = [](double v) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.3f", v);
    return std::isnan(v) ? std::string("-") : std::string(buf);
  };
  std::vector<std::vector<std::string>> rows{{"score bin", "objects", "mean score", "fraction important"}};
  if (calibrated) rows[0].insert(rows[0].end(), {"objects before", "mean score before", "fraction important before"});
  for (size_t b = 0; b < r.bins.size(); ++b) {
    const auto& a = r.bins[b];
    rows.push_back({"[" + cell(a.lo) + ", " + cell(a.hi) + (b + 1 == r.bins.size() ? "]" : ")"),
                    std::to_string(a.count), cell(a.mean_score), cell(a.fraction_important)});
    if (!calibrated) continue;
    const auto& u = r.bins_uncalibrated[b];
    rows.back().insert(rows.back().end(), {std::to_string(u.count), cell(u.mean_score), cell(u.fraction_important)});
  }
  md << aligned_table(rows) << "\n";
  if (!png.empty()) md << "![reliability diagram](" << png << ")\n\n";
  return md.str();
}

}  // namespace toi::eval
