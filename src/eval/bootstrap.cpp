#include "eval/bootstrap.h"

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <map>
#include <numeric>

#include "core/error.h"

namespace toi::eval {
namespace {


uint64_t splitmix64(uint64_t& state) {
  uint64_t z = (state += 0x9e3779b97f4a7c15ULL);
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  return z ^ (z >> 31);
}

// Objects sorted by score (descending), each with the index of its drive.
struct SortedObjects {
  std::vector<double> scores;
  std::vector<int> labels;
  std::vector<int> drive;         // index into drives
  std::vector<std::string> drives;  // sorted ids
};

SortedObjects sort_objects(const std::vector<ScoredObject>& objects) {
  std::map<std::string, int> index;
  for (const auto& o : objects) index.emplace(o.drive_id, 0);
  SortedObjects s;
  for (auto& [id, i] : index) {
    i = static_cast<int>(s.drives.size());
    s.drives.push_back(id);
  }
  std::vector<size_t> order(objects.size());
  std::iota(order.begin(), order.end(), size_t{0});
  std::stable_sort(order.begin(), order.end(),
                   [&](size_t a, size_t b) { return objects[a].score > objects[b].score; });
  for (size_t i : order) {
    if (!std::isfinite(objects[i].score))
      throw Error("eval::bootstrap", 0, "a score is not finite (expected a probability)");
    s.scores.push_back(objects[i].score);
    s.labels.push_back(objects[i].label);
    s.drive.push_back(index[objects[i].drive_id]);
  }
  return s;
}

// How many times each of `d` drives is drawn in one resample.
std::vector<int> draw_counts(int d, uint64_t& state) {
  std::vector<int> counts(static_cast<size_t>(d), 0);
  for (int k = 0; k < d; ++k) ++counts[splitmix64(state) % static_cast<uint64_t>(d)];
  return counts;
}

double resampled_ap(const SortedObjects& s, const std::vector<int>& counts,
                    std::vector<int>& weights) {
  for (size_t i = 0; i < s.drive.size(); ++i) weights[i] = counts[s.drive[i]];
  return weighted_average_precision(s.scores, s.labels, weights);
}

Interval interval_of(std::vector<double> stats, double level) {
  Interval out;
  stats.erase(std::remove_if(stats.begin(), stats.end(), [](double v) { return std::isnan(v); }),
              stats.end());
  out.resamples = static_cast<int>(stats.size());
  out.lo = percentile(stats, (1.0 - level) / 2.0);
  out.hi = percentile(stats, 1.0 - (1.0 - level) / 2.0);
  return out;
}

void check(const BootstrapOptions& o) {
  if (o.resamples <= 0) throw Error("eval::bootstrap: resamples must be positive");
  if (!(o.level > 0 && o.level < 1)) throw Error("eval::bootstrap: level must be in (0, 1)");
}

}  // namespace

double weighted_average_precision(const std::vector<double>& scores,
                                  const std::vector<int>& labels, const std::vector<int>& weights) {
  int64_t positives = 0;
  for (size_t i = 0; i < labels.size(); ++i) positives += labels[i] == 1 ? weights[i] : 0;
  if (positives == 0) return kNaN;
  int64_t tp = 0, fp = 0, tp_before = 0;
  double ap = 0;
  for (size_t i = 0; i < scores.size(); ++i) {
    (labels[i] == 1 ? tp : fp) += weights[i];
    const bool last_of_tie = i + 1 == scores.size() || scores[i + 1] != scores[i];
    if (!last_of_tie || tp + fp == 0) continue;
    ap += static_cast<double>(tp - tp_before) / static_cast<double>(positives) *
          (static_cast<double>(tp) / static_cast<double>(tp + fp));
    tp_before = tp;
  }
  return ap;
}

double percentile(std::vector<double> values, double q) {
  if (values.empty()) return kNaN;
  std::sort(values.begin(), values.end());
  const double pos = q * static_cast<double>(values.size() - 1);
  const size_t lo = static_cast<size_t>(std::floor(pos));
  const size_t hi = std::min(values.size() - 1, lo + 1);
  return values[lo] + (pos - static_cast<double>(lo)) * (values[hi] - values[lo]);
}

Interval bootstrap_drives_ci(int drives, const std::function<double(const std::vector<int>& counts)>& statistic,
                             const BootstrapOptions& options) {
  check(options);
  if (drives <= 0) return {kNaN, kNaN, 0};
  uint64_t state = options.seed ^ 0x626f6f7473747270ULL;
  std::vector<double> stats;
  stats.reserve(static_cast<size_t>(options.resamples));
  for (int r = 0; r < options.resamples; ++r) stats.push_back(statistic(draw_counts(drives, state)));
  return interval_of(std::move(stats), options.level);
}

Interval bootstrap_mean_ci(const std::vector<double>& per_drive, const BootstrapOptions& options) {
  std::vector<double> values;
  for (double v : per_drive)
    if (!std::isnan(v)) values.push_back(v);
  return bootstrap_drives_ci(static_cast<int>(values.size()), [&](const std::vector<int>& counts) {
    double sum = 0;
    int n = 0;
    for (size_t d = 0; d < values.size(); ++d) sum += counts[d] * values[d], n += counts[d];
    return sum / n;
  }, options);
}

Interval bootstrap_ap_ci(const std::vector<ScoredObject>& objects, const BootstrapOptions& options) {
  const SortedObjects s = sort_objects(objects);
  std::vector<int> weights(s.scores.size());
  return bootstrap_drives_ci(static_cast<int>(s.drives.size()),
                             [&](const std::vector<int>& counts) { return resampled_ap(s, counts, weights); }, options);
}

Interval bootstrap_ap_difference_ci(const std::vector<ScoredObject>& a,
                                    const std::vector<ScoredObject>& b,
                                    const BootstrapOptions& options) {
  check(options);
  const SortedObjects sa = sort_objects(a), sb = sort_objects(b);
  if (sa.drives != sb.drives)
    throw Error("eval::bootstrap: a paired interval needs the same drives on both sides (" +
                std::to_string(sa.drives.size()) + " and " + std::to_string(sb.drives.size()) +
                " drives)");
  if (sa.drives.empty()) return {kNaN, kNaN, 0};
  uint64_t state = options.seed ^ 0x7061697265642d64ULL;
  std::vector<int> wa(sa.scores.size()), wb(sb.scores.size());
  std::vector<double> stats;
  for (int r = 0; r < options.resamples; ++r) {
    const auto counts = draw_counts(static_cast<int>(sa.drives.size()), state);
    stats.push_back(resampled_ap(sa, counts, wa) - resampled_ap(sb, counts, wb));
  }
  return interval_of(std::move(stats), options.level);
}

namespace {

// The seeds of a row, sorted, all on one drive set (that of `drives` when given).
std::vector<SortedObjects> sort_seeds(const std::vector<std::vector<ScoredObject>>& seeds,
                                      const std::vector<std::string>* drives) {
  if (seeds.empty()) throw Error("eval::bootstrap: a row needs at least one seed");
  std::vector<SortedObjects> out;
  for (const auto& objects : seeds) {
    out.push_back(sort_objects(objects));
    const auto& want = drives ? *drives : out.front().drives;
    if (out.back().drives != want)
      throw Error("eval::bootstrap: every seed and row must score the same drives (" +
                  std::to_string(out.back().drives.size()) + " and " + std::to_string(want.size()) + " drives)");
  }
  return out;
}

// Mean over K seed indices drawn with replacement of stat(seed index).
template <class Stat>
double mean_over_drawn_seeds(size_t k, uint64_t& state, Stat stat) {
  double sum = 0;
  for (size_t i = 0; i < k; ++i) sum += stat(k == 1 ? 0 : splitmix64(state) % k);
  return sum / static_cast<double>(k);
}

}  // namespace

Interval bootstrap_seeds_ap_ci(const std::vector<std::vector<ScoredObject>>& a, const BootstrapOptions& options) {
  check(options);
  const auto sa = sort_seeds(a, nullptr);
  const int d = static_cast<int>(sa.front().drives.size());
  if (d == 0) return {kNaN, kNaN, 0};
  uint64_t state = options.seed ^ 0x7365656473617021ULL;
  std::vector<std::vector<int>> w;
  for (const auto& s : sa) w.emplace_back(s.scores.size());
  std::vector<double> stats;
  for (int r = 0; r < options.resamples; ++r) {
    const auto counts = draw_counts(d, state);
    stats.push_back(mean_over_drawn_seeds(sa.size(), state, [&](size_t s) { return resampled_ap(sa[s], counts, w[s]); }));
  }
  return interval_of(std::move(stats), options.level);
}

Interval bootstrap_seeds_ap_difference_ci(const std::vector<std::vector<ScoredObject>>& a,
                                          const std::vector<std::vector<ScoredObject>>& b,
                                          const BootstrapOptions& options) {
  check(options);
  if (a.size() != b.size())
    throw Error("eval::bootstrap: paired rows need the same number of seeds (" + std::to_string(a.size()) + " and " +
                std::to_string(b.size()) + ")");
  const auto sa = sort_seeds(a, nullptr);
  const auto sb = sort_seeds(b, &sa.front().drives);
  const int d = static_cast<int>(sa.front().drives.size());
  if (d == 0) return {kNaN, kNaN, 0};
  uint64_t state = options.seed ^ 0x7365656470616972ULL;
  std::vector<std::vector<int>> wa, wb;
  for (const auto& s : sa) wa.emplace_back(s.scores.size());
  for (const auto& s : sb) wb.emplace_back(s.scores.size());
  std::vector<double> stats;
  for (int r = 0; r < options.resamples; ++r) {
    const auto counts = draw_counts(d, state);
    stats.push_back(mean_over_drawn_seeds(sa.size(), state, [&](size_t s) {
      return resampled_ap(sa[s], counts, wa[s]) - resampled_ap(sb[s], counts, wb[s]);
    }));
  }
  return interval_of(std::move(stats), options.level);
}

}  // namespace toi::eval
