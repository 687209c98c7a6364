// MATLAB's pchip and Ohn-Bar's rank spreading / merging, against values derived by hand.
#include "data/pchip.h"

#include <gtest/gtest.h>

#include <limits>

#include "core/error.h"
#include "data/parsers.h"

namespace toi::data {
namespace {

// x = [1 2 3 4], y = [1 3 2 1]: h = 1 everywhere, secants del = [2 -1 -1].
// Slopes (pchip.m):
//   d(2): del 2 and -1 differ in sign -> 0.
//   d(3): del -1 and -1 agree -> harmonic mean (3 + 3) / (3 / -1 + 3 / -1) = -1.
//   d(1) = ((2*1 + 1) * 2 - 1 * (-1)) / (1 + 1) = 7/2 = 3.5; sign(3.5) = sign(2); del 2 and -1
//          differ in sign but |3.5| <= |3 * 2| = 6 -> kept, 3.5.
//   d(4) = ((2*1 + 1) * (-1) - 1 * (-1)) / 2 = -1; signs agree -> -1.
// Pieces (pwch.m: c3 = (dzdxdx - dzzdx) / h, c2 = 2 dzzdx - dzdxdx, dzzdx = (del - d_k) / h,
// dzdxdx = (d_k+1 - del) / h), s = x - x_k:
//   [1,2]: dzzdx = 2 - 3.5 = -1.5, dzdxdx = 0 - 2 = -2 -> p = 1 + 3.5 s - s^2 - 0.5 s^3.
//          p(1.5) = 1 + 1.75 - 0.25 - 0.0625 = 2.4375;  p(0) (s = -1) = 1 - 3.5 - 1 + 0.5 = -3.
//   [2,3]: dzzdx = -1 - 0 = -1, dzdxdx = -1 + 1 = 0 -> p = 3 - 2 s^2 + s^3.
//          p(2.5) = 3 - 0.5 + 0.125 = 2.625.
//   [3,4]: dzzdx = -1 + 1 = 0, dzdxdx = -1 + 1 = 0 -> p = 2 - s.
//          p(3.5) = 1.5;  p(5) (s = 2) = 0.
TEST(Pchip, MatchesMatlabOnASmallCase) {
  const std::vector<double> x = {1, 2, 3, 4}, y = {1, 3, 2, 1};
  const auto d = pchip_slopes(x, y);
  ASSERT_EQ(d.size(), 4u);
  EXPECT_DOUBLE_EQ(d[0], 3.5);
  EXPECT_DOUBLE_EQ(d[1], 0.0);
  EXPECT_DOUBLE_EQ(d[2], -1.0);
  EXPECT_DOUBLE_EQ(d[3], -1.0);
  const auto v = pchip(x, y, {1.5, 2.5, 3.5, 0, 5, 1, 2, 3, 4});
  ASSERT_EQ(v.size(), 9u);
  EXPECT_NEAR(v[0], 2.4375, 1e-12);
  EXPECT_NEAR(v[1], 2.625, 1e-12);
  EXPECT_NEAR(v[2], 1.5, 1e-12);
  EXPECT_NEAR(v[3], -3.0, 1e-12);  // extrapolated with the first piece
  EXPECT_NEAR(v[4], 0.0, 1e-12);   // extrapolated with the last piece
  for (size_t i = 0; i < 4; ++i) EXPECT_NEAR(v[5 + i], y[i], 1e-12) << "at x = " << x[i];
}

// Unequal spacing checks the weights of the harmonic mean. x = [0 1 3], y = [0 2 3]:
// h = [1 2], del = [2 0.5].
//   d(2): w1 = 2 h2 + h1 = 5 (for del1), w2 = h2 + 2 h1 = 4 (for del2):
//         (5 + 4) / (5 / 2 + 4 / 0.5) = 9 / 10.5 = 6/7 (swapped weights would give 0.75).
//   d(1) = ((2*1 + 2) * 2 - 1 * 0.5) / 3 = 2.5.
//   d(3) = ((2*2 + 1) * 0.5 - 2 * 2) / 3 = -0.5: sign differs from del = 0.5 -> 0.
//   [1,3] at x = 2 (s = 1): dzzdx = (0.5 - 6/7) / 2 = -5/28, dzdxdx = (0 - 0.5) / 2 = -7/28,
//         c3 = (-7/28 + 5/28) / 2 = -1/28, c2 = -10/28 + 7/28 = -3/28
//         -> 2 + 6/7 - 3/28 - 1/28 = 2 + 5/7.
TEST(Pchip, WeighsUnequalIntervalsAsMatlab) {
  const std::vector<double> x = {0, 1, 3}, y = {0, 2, 3};
  const auto d = pchip_slopes(x, y);
  EXPECT_DOUBLE_EQ(d[0], 2.5);
  EXPECT_NEAR(d[1], 6.0 / 7.0, 1e-15);
  EXPECT_DOUBLE_EQ(d[2], 0.0);
  EXPECT_NEAR(pchip(x, y, {2})[0], 2.0 + 5.0 / 7.0, 1e-12);
}

TEST(Pchip, TwoPointsAreAStraightLine) {
  const auto v = pchip({0, 10}, {1, 3}, {0, 2.5, 5, 10, -5, 20});
  EXPECT_NEAR(v[0], 1.0, 1e-12);
  EXPECT_NEAR(v[1], 1.5, 1e-12);
  EXPECT_NEAR(v[2], 2.0, 1e-12);
  EXPECT_NEAR(v[3], 3.0, 1e-12);
  EXPECT_NEAR(v[4], 0.0, 1e-12);  // the line extends both ways
  EXPECT_NEAR(v[5], 5.0, 1e-12);
  EXPECT_EQ(pchip_slopes({0, 10}, {1, 3}), (std::vector<double>{0.2, 0.2}));
}

TEST(Pchip, ConstantStaysConstant) {
  for (double q : pchip({0, 10, 20, 30, 40}, {2, 2, 2, 2, 2}, {-7, 0, 3, 10, 15.5, 33, 40, 52}))
    EXPECT_EQ(q, 2.0);
}

// Shape preservation: monotone data give a monotone interpolant without overshoot (a cubic
// spline through these points overshoots 3 between x = 2 and x = 5).
TEST(Pchip, MonotoneDataDoNotOvershoot) {
  const std::vector<double> x = {0, 1, 2, 5}, y = {0, 0.1, 3, 3.2};
  double previous = -1;
  for (double q = 0; q <= 5; q += 0.05) {
    const double v = pchip(x, y, {q})[0];
    EXPECT_GE(v, previous - 1e-12) << q;
    EXPECT_LE(v, 3.2 + 1e-12) << q;
    previous = v;
  }
}

TEST(Pchip, RefusesBadPoints) {
  EXPECT_THROW(pchip({1}, {1}, {1}), Error);
  EXPECT_THROW(pchip({1, 2}, {1}, {1}), Error);
  EXPECT_THROW(pchip({1, 1, 2}, {1, 2, 3}, {1}), Error);
  EXPECT_THROW(pchip({2, 1}, {1, 2}, {1}), Error);
  EXPECT_THROW(pchip({1, 2}, {1, std::numeric_limits<double>::quiet_NaN()}, {1}), Error);
}

// ---- Ohn-Bar's merge ------------------------------------------------------------------
TEST(MedianRankUp, RoundsTheMedianTowardsTheLessImportantRank) {
  EXPECT_EQ(median_rank_up({1, 2}), 2);              // median 1.5 -> 2
  EXPECT_EQ(median_rank_up({1, 1, 2}), 1);           // odd: the middle one
  EXPECT_EQ(median_rank_up({3, 1}), 2);              // median 2
  EXPECT_EQ(median_rank_up({2, 1, 2, 1}), 2);        // 1 1 2 2 -> 1.5 -> 2 (median_rank gives 1)
  EXPECT_EQ(median_rank_up({2, 3, 3, 2, 1, 1}), 2);  // 1 1 2 2 3 3 -> 2
  EXPECT_EQ(median_rank_up({3}), 3);
  EXPECT_THROW(median_rank_up({}), Error);
}

TEST(InterpolateTrackRanks, OneAnnotationIsConstantAlongTheTrack) {
  EXPECT_EQ(interpolate_track_ranks({20}, {1}, 0, 40), std::vector<int>(41, 1));
  EXPECT_EQ(interpolate_track_ranks({20}, {3}, 20, 20), std::vector<int>{3});
}

TEST(InterpolateTrackRanks, RoundsHalvesUpAndClipsExtrapolation) {
  // Two annotations: the line 1 + f / 10; 1.5 at f = 5 rounds (as MATLAB) away from zero to 2.
  EXPECT_EQ(interpolate_track_ranks({0, 10}, {1, 2}, 0, 10),
            (std::vector<int>{1, 1, 1, 1, 1, 2, 2, 2, 2, 2, 2}));
  // The line 1 + (f - 10) / 5 extrapolates to -1 at f = 0 and 5 at f = 30: clipped to 1..3.
  const auto r = interpolate_track_ranks({10, 20}, {1, 3}, 0, 30);
  ASSERT_EQ(r.size(), 31u);
  EXPECT_EQ(r[0], 1);
  EXPECT_EQ(r[12], 1);  // 1.4
  EXPECT_EQ(r[13], 2);  // 1.6
  EXPECT_EQ(r[15], 2);
  EXPECT_EQ(r[30], 3);
  // Three annotations 1 3 2 1 at frames 10 20 30 40 (the pchip case above, scaled by 10):
  // frame 15 -> 2.4375 -> 2, 25 -> 2.625 -> 3, 34 -> 1.6 -> 2, 36 -> 1.4 -> 1, 0 -> -3 -> 1,
  // 50 -> 0 -> 1. (Not frame 35: 1.5 up to rounding error in the scaled slopes, a coin toss.)
  const auto s = interpolate_track_ranks({10, 20, 30, 40}, {1, 3, 2, 1}, 0, 50);
  EXPECT_EQ(s[15], 2);
  EXPECT_EQ(s[25], 3);
  EXPECT_EQ(s[34], 2);
  EXPECT_EQ(s[36], 1);
  EXPECT_EQ(s[0], 1);
  EXPECT_EQ(s[50], 1);
  // Ranks 3 1 3 at frames 0 10 20: d = [-0.4 0 0.4]; at frame 5 the Hermite piece is exactly
  // 0.5 * 3 + 0.125 * 10 * (-0.4) + 0.5 * 1 = 1.5, but evaluated as ppval does it comes out
  // 1.4999999999999998. The rank is MATLAB's round of the half: 2, not 1.
  EXPECT_NEAR(pchip({0, 10, 20}, {3, 1, 3}, {5})[0], 1.5, 1e-12);
  const auto t = interpolate_track_ranks({0, 10, 20}, {3, 1, 3}, 0, 20);
  EXPECT_EQ(t[4], 2);  // 1.72
  EXPECT_EQ(t[5], 2);
  EXPECT_EQ(t[6], 1);   // 1.32
  EXPECT_EQ(t[15], 2);  // the mirror image: 1.5 again
  EXPECT_THROW(interpolate_track_ranks({}, {}, 0, 1), Error);
  EXPECT_THROW(interpolate_track_ranks({0}, {1}, 2, 1), Error);
}

TEST(OhnBarMergeName, ParsesTheTwoChoices) {
  EXPECT_EQ(ohnbar_merge_from_name("pchip"), OhnBarMerge::kPchip);
  EXPECT_EQ(ohnbar_merge_from_name("annotated"), OhnBarMerge::kAnnotated);
  EXPECT_THROW(ohnbar_merge_from_name("linear"), Error);
}

}  // namespace
}  // namespace toi::data
