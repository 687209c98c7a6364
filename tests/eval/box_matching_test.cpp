#include "eval/box_matching.h"

#include <gtest/gtest.h>

namespace toi::eval {
namespace {

FrameBox box(int frame, int id, double x1, double y1, double x2, double y2, int label, double score) {
  return FrameBox{frame, id, x1, y1, x2, y2, label, score};
}

TEST(BoxMatching, MatchedMissedAndFalseAlarmBoxes) {
  // Frame 0: truth 1 (important) matched by track 7 (IoU 0.9); truth 2 (unimportant) has no
  // box near it: score 0. Track 8 overlaps nothing: a false alarm, label 0.
  // Frame 1: truth 1 again, but track 7's box overlaps it by IoU 1/3 < 0.5: a miss and a false alarm.
  const std::vector<FrameBox> truth = {box(0, 1, 0, 0, 10, 10, 1, 0), box(0, 2, 50, 50, 60, 60, 0, 0),
                                       box(1, 1, 0, 0, 10, 10, 1, 0)};
  const std::vector<FrameBox> pred = {box(0, 7, 0, 0, 10, 9, 0, 0.8), box(0, 8, 100, 100, 110, 110, 0, 0.6),
                                      box(1, 7, 5, 0, 15, 10, 0, 0.7)};
  MatchCounts counts;
  const auto out = match_to_ground_truth("0011", truth, pred, 0.5, &counts);
  ASSERT_EQ(out.size(), 5u);
  EXPECT_EQ(counts.missed, 2);     // truth 2 at frame 0, truth 1 at frame 1
  EXPECT_EQ(counts.unmatched, 2);  // track 8 at frame 0, track 7 at frame 1
  EXPECT_EQ(out[0].obj_id, 1);
  EXPECT_EQ(out[0].label, 1);
  EXPECT_DOUBLE_EQ(out[0].score, 0.8);
  EXPECT_EQ(out[1].obj_id, 2);
  EXPECT_DOUBLE_EQ(out[1].score, 0.0);
  EXPECT_EQ(out[2].obj_id, -8);
  EXPECT_EQ(out[2].label, 0);
  EXPECT_DOUBLE_EQ(out[2].score, 0.6);
  EXPECT_EQ(out[3].frame, 1);
  EXPECT_DOUBLE_EQ(out[3].score, 0.0);  // IoU 50 / 150 below 0.5: missed
  EXPECT_EQ(out[4].obj_id, -7);
  EXPECT_EQ(out[0].drive_id, "0011");
}

TEST(BoxMatching, OneToOneByOptimalAssignment) {
  // Two truths side by side, two predictions: the greedy choice of the first truth's best box
  // would leave the second unmatched; the optimal assignment matches both.
  const std::vector<FrameBox> truth = {box(0, 1, 0, 0, 10, 10, 1, 0), box(0, 2, 4, 0, 14, 10, 0, 0)};
  const std::vector<FrameBox> pred = {box(0, 5, 2, 0, 12, 10, 0, 0.9), box(0, 6, 0, 0, 9, 10, 0, 0.1)};
  const auto out = match_to_ground_truth("d", truth, pred);
  ASSERT_EQ(out.size(), 2u);
  EXPECT_DOUBLE_EQ(out[0].score, 0.1);  // truth 1 <- pred 6 (IoU 0.9)
  EXPECT_DOUBLE_EQ(out[1].score, 0.9);  // truth 2 <- pred 5 (IoU 8/12)
}

}  // namespace
}  // namespace toi::eval
