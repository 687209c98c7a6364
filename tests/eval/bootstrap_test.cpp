// Drive-bootstrap confidence intervals of the AP (src/eval/bootstrap.h).
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "core/error.h"
#include "eval/bootstrap.h"
#include "eval/metrics.h"

namespace toi::eval {
namespace {

// `drives` drives of `per_drive` objects; 20 % important; an important object scores
// U(0.3, 1), an unimportant one U(0, 0.7), both rounded to 0.01 so that ties occur.
std::vector<ScoredObject> synthetic_drives(int drives, int per_drive, uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(0, 1);
  std::vector<ScoredObject> out;
  for (int d = 0; d < drives; ++d)
    for (int i = 0; i < per_drive; ++i) {
      const int label = u(rng) < 0.2 ? 1 : 0;
      const double s = label ? 0.3 + 0.7 * u(rng) : 0.7 * u(rng);
      out.push_back({"d" + std::to_string(d), i, i, label, std::round(s * 100) / 100});
    }
  return out;
}

TEST(WeightedAveragePrecision, UnitWeightsEqualAveragePrecisionWithTies) {
  auto objects = synthetic_drives(3, 200, 7);
  std::sort(objects.begin(), objects.end(),
            [](const ScoredObject& a, const ScoredObject& b) { return a.score > b.score; });
  const std::vector<int> ones(objects.size(), 1);
  EXPECT_NEAR(weighted_average_precision(scores_of(objects), labels_of(objects), ones),
              average_precision(scores_of(objects), labels_of(objects)), 1e-12);
}

TEST(WeightedAveragePrecision, WeightTwoEqualsADuplicate) {
  // scores 0.9 0.8 0.7 0.1, labels 1 0 1 0; weight 2 on the 0.8 negative.
  const std::vector<double> s{0.9, 0.8, 0.7, 0.1};
  const std::vector<int> l{1, 0, 1, 0};
  const double dup = average_precision({0.9, 0.8, 0.8, 0.7, 0.1}, {1, 0, 0, 1, 0});
  EXPECT_NEAR(weighted_average_precision(s, l, {1, 2, 1, 1}), dup, 1e-12);
  EXPECT_NEAR(dup, (1.0 + 2.0 / 4.0) / 2.0, 1e-12);
  // Weight 0 removes an object.
  EXPECT_NEAR(weighted_average_precision(s, l, {1, 0, 1, 1}), 1.0, 1e-12);
}

TEST(Percentile, InterpolatesLikeNumpy) {
  EXPECT_DOUBLE_EQ(percentile({1, 2, 3, 4}, 0.5), 2.5);
  EXPECT_DOUBLE_EQ(percentile({4, 1, 3, 2}, 0.0), 1.0);
  EXPECT_DOUBLE_EQ(percentile({1, 2, 3, 4}, 0.025), 1.075);
  EXPECT_TRUE(std::isnan(percentile({}, 0.5)));
}

TEST(BootstrapCi, ContainsTheTrueApAndNarrowsWithMoreDrives) {
  // The population AP of the generator, from one very large sample.
  const auto population = synthetic_drives(1, 400000, 99);
  const double truth = average_precision(scores_of(population), labels_of(population));
  BootstrapOptions options;
  options.resamples = 1000;
  const auto few = synthetic_drives(8, 60, 1), many = synthetic_drives(64, 60, 2);
  const Interval a = bootstrap_ap_ci(few, options), b = bootstrap_ap_ci(many, options);
  EXPECT_LE(a.lo, truth);
  EXPECT_GE(a.hi, truth);
  EXPECT_LE(b.lo, truth);
  EXPECT_GE(b.hi, truth);
  EXPECT_LT(b.hi - b.lo, 0.6 * (a.hi - a.lo));  // 8x the drives: about 1/sqrt(8) the width
  EXPECT_EQ(a.resamples, 1000);
  // The point estimate lies inside its own interval.
  const double ap = average_precision(scores_of(few), labels_of(few));
  EXPECT_LE(a.lo, ap);
  EXPECT_GE(a.hi, ap);
}

TEST(BootstrapCi, IsDeterministicForASeedAndDegenerateForIdenticalDrives) {
  const auto objects = synthetic_drives(10, 50, 3);
  BootstrapOptions options;
  options.resamples = 200;
  const Interval a = bootstrap_ap_ci(objects, options), b = bootstrap_ap_ci(objects, options);
  EXPECT_EQ(a.lo, b.lo);
  EXPECT_EQ(a.hi, b.hi);
  // Every drive a copy of one drive: every resample pools the same distribution.
  std::vector<ScoredObject> copies;
  for (int d = 0; d < 5; ++d)
    for (auto o : synthetic_drives(1, 50, 4)) {
      o.drive_id = "c" + std::to_string(d);
      copies.push_back(o);
    }
  const Interval c = bootstrap_ap_ci(copies, options);
  EXPECT_NEAR(c.lo, c.hi, 1e-12);
  EXPECT_NEAR(c.lo, average_precision(scores_of(copies), labels_of(copies)), 1e-12);
}

TEST(BootstrapCi, PairedDifferenceOfAModelWithItselfIsZero) {
  const auto objects = synthetic_drives(10, 50, 5);
  BootstrapOptions options;
  options.resamples = 100;
  const Interval d = bootstrap_ap_difference_ci(objects, objects, options);
  EXPECT_DOUBLE_EQ(d.lo, 0.0);
  EXPECT_DOUBLE_EQ(d.hi, 0.0);
  // A better model (perfect scores) is ahead on every resample.
  auto perfect = objects;
  for (auto& o : perfect) o.score = o.label;
  const Interval e = bootstrap_ap_difference_ci(perfect, objects, options);
  EXPECT_GT(e.lo, 0.0);
  auto other = objects;
  other.pop_back();
  other.back().drive_id = "elsewhere";
  EXPECT_THROW(bootstrap_ap_difference_ci(objects, other, options), Error);
}

// Rows with K seeds: one seed is the drive bootstrap; seeds that disagree widen the interval
// (the seed variance is in it); a row paired with itself differs by 0; a row better on every
// seed and drive is ahead on every resample.
TEST(BootstrapSeeds, HoldDriveAndSeedVarianceAndPairBySeed) {
  BootstrapOptions options;
  options.resamples = 400;
  const auto one = synthetic_drives(10, 60, 5);
  const Interval k1 = bootstrap_seeds_ap_ci({one}, options);
  EXPECT_GT(k1.resamples, 300);
  EXPECT_LT(k1.lo, k1.hi);
  // Three identical seeds: the same spread as one (drive variance only).
  const Interval same = bootstrap_seeds_ap_ci({one, one, one}, options);
  EXPECT_NEAR(same.hi - same.lo, k1.hi - k1.lo, 0.35 * (k1.hi - k1.lo));
  // Seeds of very different quality: a wider interval than any one seed's.
  auto noisy = one, perfect = one;
  for (auto& o : noisy) o.score = 0.5;  // no information: AP = the positive rate
  for (auto& o : perfect) o.score = o.label;
  const Interval mixed = bootstrap_seeds_ap_ci({noisy, one, perfect}, options);
  EXPECT_GT(mixed.hi - mixed.lo, 1.5 * (k1.hi - k1.lo));

  const Interval self = bootstrap_seeds_ap_difference_ci({one, noisy}, {one, noisy}, options);
  EXPECT_DOUBLE_EQ(self.lo, 0.0);
  EXPECT_DOUBLE_EQ(self.hi, 0.0);
  const Interval ahead = bootstrap_seeds_ap_difference_ci({perfect, perfect}, {one, noisy}, options);
  EXPECT_GT(ahead.lo, 0.0);
  EXPECT_THROW(bootstrap_seeds_ap_difference_ci({one}, {one, one}, options), Error);
  auto other = one;
  other.back().drive_id = "elsewhere";
  EXPECT_THROW(bootstrap_seeds_ap_ci({one, other}, options), Error);
  EXPECT_THROW(bootstrap_seeds_ap_ci({}, options), Error);
}

TEST(BootstrapCi, UndefinedWithoutDrivesOrPositives) {
  BootstrapOptions options;
  EXPECT_TRUE(std::isnan(bootstrap_ap_ci({}, options).lo));
  std::vector<ScoredObject> negatives{{"a", 0, 1, 0, 0.3}, {"b", 0, 1, 0, 0.6}};
  const Interval i = bootstrap_ap_ci(negatives, options);
  EXPECT_TRUE(std::isnan(i.lo));
  EXPECT_EQ(i.resamples, 0);
  options.resamples = 0;
  EXPECT_THROW(bootstrap_ap_ci(negatives, options), Error);
}

}  // namespace
}  // namespace toi::eval
