// Causal per-track smoothing of scores (src/eval/smoothing.h).
#include "eval/smoothing.h"

#include <gtest/gtest.h>

#include <cmath>

#include "core/error.h"

namespace toi::eval {
namespace {

TEST(TrackScoreSmoother, WeighsThePastByItsAgeInFrames) {
  TrackScoreSmoother s(0.5);
  EXPECT_DOUBLE_EQ(s.update("d", 1, 0, 1.0), 1.0);             // a new track starts at its score
  EXPECT_DOUBLE_EQ(s.update("d", 1, 1, 0.0), 0.5);             // 0.5 * 1 + 0.5 * 0
  EXPECT_DOUBLE_EQ(s.update("d", 1, 3, 1.0), 0.25 * 0.5 + 0.75);  // two frames later: a^2
  EXPECT_DOUBLE_EQ(s.update("d", 2, 3, 0.2), 0.2);             // another track is its own
  EXPECT_DOUBLE_EQ(s.update("e", 1, 4, 0.3), 0.3);             // and so is one of another drive
  EXPECT_DOUBLE_EQ(s.update("d", 1, 3 + kSmoothMaxGap + 1, 0.1), 0.1);  // lost too long: afresh
  EXPECT_DOUBLE_EQ(s.update("d", 1, 2, 0.7), 0.7);             // going back in time: afresh
}

TEST(TrackScoreSmoother, RefusesAWeightOutsideZeroToOne) {
  EXPECT_THROW(TrackScoreSmoother(1.0), Error);
  EXPECT_THROW(TrackScoreSmoother(-0.1), Error);
  EXPECT_THROW(TrackScoreSmoother(std::nan("")), Error);
  EXPECT_NO_THROW(TrackScoreSmoother(0.0));
}

TEST(SmoothTrackScores, EqualsTheStreamingSmootherAndKeepsTheOrder) {
  // Objects in clip order (frame-major), as scoring gives them.
  std::vector<ScoredObject> objects;
  for (int f = 0; f < 6; ++f)
    for (int id : {1, 2})
      if (!(id == 2 && f == 2)) objects.push_back({"0001", f, id, id == 1, 0.1 * f + 0.3 * id});
  std::vector<ScoredObject> smoothed = objects;
  smooth_track_scores(smoothed, 0.8);
  TrackScoreSmoother stream(0.8);
  ASSERT_EQ(smoothed.size(), objects.size());
  for (size_t i = 0; i < objects.size(); ++i) {
    EXPECT_EQ(smoothed[i].frame, objects[i].frame);
    EXPECT_EQ(smoothed[i].obj_id, objects[i].obj_id);
    EXPECT_EQ(smoothed[i].label, objects[i].label);
    EXPECT_DOUBLE_EQ(smoothed[i].score, stream.update("0001", objects[i].obj_id, objects[i].frame, objects[i].score));
  }
  std::vector<ScoredObject> same = objects;
  smooth_track_scores(same, 0.0);
  for (size_t i = 0; i < objects.size(); ++i) EXPECT_EQ(same[i].score, objects[i].score);
}

TEST(SmoothTrackScores, UsesOnlyTheTrackSPast) {
  // Changing a later score never changes an earlier smoothed one.
  std::vector<ScoredObject> a{{"d", 0, 1, 0, 0.2}, {"d", 1, 1, 0, 0.4}, {"d", 2, 1, 0, 0.9}};
  std::vector<ScoredObject> b = a;
  b[2].score = 0.0;
  smooth_track_scores(a, 0.7);
  smooth_track_scores(b, 0.7);
  EXPECT_EQ(a[0].score, b[0].score);
  EXPECT_EQ(a[1].score, b[1].score);
  EXPECT_NE(a[2].score, b[2].score);
}

}  // namespace
}  // namespace toi::eval
