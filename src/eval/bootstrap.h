#pragma once
// Confidence intervals by resampling drives (DESIGN.md "Evaluation protocol"): frames of one drive
// are near copies, so the unit of independent evidence is the drive, not the object. A bootstrap
// resample draws D drives with replacement from the D drives scored and pools every object of
// every drawn drive (a drive drawn twice counts twice); the statistic is the pooled AP of that
// resample. The interval is the percentile interval of the resampled statistics.
// Standard library only; deterministic for a seed (splitmix64).
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "eval/report.h"

namespace toi::eval {

struct BootstrapOptions {
  int resamples = 1000;  // number of drive resamples
  double level = 0.95;   // coverage of the interval
  uint64_t seed = 0;     // resampling seed
};

// Percentile interval of any statistic over drive resamples: `statistic(counts)`, counts[d] = how
// many times drive d (0 .. drives - 1) is drawn in the resample. NaN statistics are left out (the
// interval's resamples counts the others); no drive: NaN. Throws toi::Error on bad options.
Interval bootstrap_drives_ci(int drives, const std::function<double(const std::vector<int>& counts)>& statistic,
                             const BootstrapOptions& options);

// Percentile interval of the mean of per-drive values (e.g. each drive's AP) over resamples of
// those drives; NaN values (a drive without an important object) are left out first.
Interval bootstrap_mean_ci(const std::vector<double>& per_drive, const BootstrapOptions& options);

// Percentile interval of the pooled AP over drive resamples of `objects` (grouped by drive_id).
Interval bootstrap_ap_ci(const std::vector<ScoredObject>& objects, const BootstrapOptions& options);

// Paired interval of AP(a) - AP(b): `a` and `b` score the same drives (e.g. two ablation rows or
// two models under the same folds); each resample draws drives once and pools those drives'
// objects of a and of b, so drive difficulty cancels. Throws toi::Error when the drive sets differ.
Interval bootstrap_ap_difference_ci(const std::vector<ScoredObject>& a,
                                    const std::vector<ScoredObject>& b,
                                    const BootstrapOptions& options);

// Rows trained with K seeds (ablations): `a[s]` are the objects seed s of a row scored, every
// seed on the same drives. Each resample draws the drives with replacement (one draw shared by
// all seeds and both rows) and K seed indices with replacement (the same indices for both rows,
// whose seed s was trained with the same train.seed), and takes the mean over the drawn seeds of
// the pooled AP of the drawn drives; so the interval holds both the drive and the seed variance.
// The statistic of bootstrap_seeds_ap_ci is that mean AP; of the paired difference, the mean of
// AP(a_s) - AP(b_s). K = 1 reduces to the intervals above. Throws toi::Error on no seed, a
// different seed count or drive set between rows or seeds.
Interval bootstrap_seeds_ap_ci(const std::vector<std::vector<ScoredObject>>& a, const BootstrapOptions& options);
Interval bootstrap_seeds_ap_difference_ci(const std::vector<std::vector<ScoredObject>>& a,
                                          const std::vector<std::vector<ScoredObject>>& b,
                                          const BootstrapOptions& options);
// AP of objects with integer weights (a weight-k object counts k times); the weighted form of
// average_precision (identical for unit weights). scores must be sorted descending.
double weighted_average_precision(const std::vector<double>& sorted_scores,
                                  const std::vector<int>& sorted_labels,
                                  const std::vector<int>& weights);

// Percentile `q` in [0, 1] of `values` (linear interpolation between order statistics, as
// numpy.percentile's default). NaN for an empty vector.
double percentile(std::vector<double> values, double q);

}  // namespace toi::eval
