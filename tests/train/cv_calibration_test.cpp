// The out-of-fold calibration of a nested CV: maps fitted on each fold's inner scores, applied
// to its test scores; an over-confident model's ECE falls, every fold's ranking stays.
#include "train/cv_calibration.h"

#include <gtest/gtest.h>

#include "core/error.h"
#include "eval/metrics.h"

namespace toi::train {
namespace {

// n objects of one drive whose score s_i = 0.5 + 0.5 i / n and whose label is 1 for one in four
// of the upper half: scores far above the fraction important.
std::vector<eval::ScoredObject> over_confident(const std::string& drive, int n) {
  std::vector<eval::ScoredObject> out;
  for (int i = 0; i < n; ++i)
    out.push_back({drive, i, 1, (i >= n / 2 && i % 4 == 0) ? 1 : 0, 0.5 + 0.5 * i / n});
  return out;
}

TEST(CvCalibration, LowersTheEceOfAnOverConfidentModelAndKeepsEachFoldsRanking) {
  std::vector<FoldScores> folds{{over_confident("a", 200), over_confident("b", 80)},
                                {over_confident("c", 200), over_confident("d", 80)}};
  const auto rows = cv_calibration(folds);
  ASSERT_EQ(rows.size(), 3u);
  EXPECT_EQ(rows[0].method, "none");
  EXPECT_EQ(rows[1].method, "platt");
  EXPECT_EQ(rows[2].method, "isotonic");
  EXPECT_GT(rows[0].ece, 0.5);
  EXPECT_LT(rows[1].ece, 0.5 * rows[0].ece);
  EXPECT_LT(rows[2].ece, 0.5 * rows[0].ece);
  // Both folds' test sets are alike, so their maps are too: the pooled AP is the model's own.
  for (const auto& r : rows) EXPECT_NEAR(r.ap, rows[0].ap, 1e-9) << r.method;
  for (const auto& r : rows) EXPECT_EQ(r.bins.size(), static_cast<size_t>(eval::kCalibrationBins));
  EXPECT_NE(cv_calibration_markdown(rows, "reliability.png").find("isotonic"), std::string::npos);
  folds[1].inner.clear();
  EXPECT_THROW(cv_calibration(folds), Error);
}

}  // namespace
}  // namespace toi::train
