#include "track/tracker.h"

#include <gtest/gtest.h>

#include <map>
#include <set>

#include "core/error.h"
#include "data/parsers.h"

namespace toi::track {
namespace {

data::Detection det(float x1, float y1, float w, float h, double score, std::string type = "") {
  return data::Detection{0, data::Box{x1, y1, x1 + w, y1 + h}, score, std::move(type)};
}

// Track ids of a frame's output, keyed by which true object each box overlaps most.
std::map<int, int> id_by_truth(const std::vector<TrackedObject>& out, const std::vector<data::Box>& truth) {
  std::map<int, int> ids;
  for (const auto& o : out) {
    int best = -1;
    double best_iou = 0.3;
    for (size_t k = 0; k < truth.size(); ++k)
      if (iou(o.box, truth[k]) > best_iou) best_iou = iou(o.box, truth[k]), best = static_cast<int>(k);
    if (best >= 0) ids[best] = o.track_id;
  }
  return ids;
}

TEST(Tracker, IouOfHandComputedBoxes) {
  EXPECT_DOUBLE_EQ(iou({0, 0, 10, 10}, {5, 0, 15, 10}), 50.0 / 150.0);
  EXPECT_DOUBLE_EQ(iou({0, 0, 10, 10}, {10, 0, 20, 10}), 0.0);
  EXPECT_DOUBLE_EQ(iou({0, 0, 10, 10}, {0, 0, 10, 10}), 1.0);
}

TEST(Tracker, ConfirmsAfterMinHitsAndKeepsIds) {
  TrackConfig c;
  c.min_hits = 3;
  Tracker t(c);
  // Frame 1: born and confirmed at once (the stream's first frame).
  EXPECT_EQ(t.update({det(0, 0, 20, 40, 0.9)}).size(), 1u);
  // A second object appears at frame 2: reported only from its third hit (frame 4).
  for (int f = 2; f <= 5; ++f) {
    const auto out = t.update({det(2.0f * f, 0, 20, 40, 0.9), det(200, 0, 20, 40, 0.9)});
    ASSERT_EQ(out.size(), f >= 4 ? 2u : 1u) << "frame " << f;
    EXPECT_EQ(out[0].track_id, 1);
    if (f >= 4) EXPECT_EQ(out[1].track_id, 2);
  }
}

TEST(Tracker, AConstructedSceneWithACrossingAnOcclusionAndALowScoreBox) {
  // Two pedestrians walk towards each other along one row (A from the left, B from the right),
  // pass at frame 10 and go on; B is hidden from frame 14 to 17 (no detection), then seen again;
  // at frame 20 A's box comes with score 0.3 (partly occluded): only the second association
  // (low-score detections against tracks still unmatched) keeps A's track alive and reported.
  TrackConfig c;
  Tracker t(c);
  std::set<int> ids_a, ids_b;
  bool a_reported_at_low = false;
  for (int f = 0; f <= 24; ++f) {
    const data::Box a{static_cast<float>(100 + 10 * f), 100, static_cast<float>(140 + 10 * f), 200};
    const data::Box b{static_cast<float>(300 - 10 * f), 105, static_cast<float>(340 - 10 * f), 205};
    std::vector<data::Detection> dets;
    const double score_a = f == 20 ? 0.3 : 0.9;
    dets.push_back({f, a, score_a, ""});
    if (f < 14 || f > 17) dets.push_back({f, b, 0.9, ""});
    const auto out = t.update(dets);
    const auto ids = id_by_truth(out, {a, b});
    if (ids.count(0)) ids_a.insert(ids.at(0));
    if (ids.count(1)) ids_b.insert(ids.at(1));
    if (f == 20) a_reported_at_low = ids.count(0) > 0;
  }
  EXPECT_EQ(ids_a.size(), 1u) << "A's id changed";
  EXPECT_EQ(ids_b.size(), 1u) << "B's id changed (crossing or occlusion)";
  EXPECT_NE(*ids_a.begin(), *ids_b.begin());
  EXPECT_TRUE(a_reported_at_low) << "the low-score box of A was not associated";

  // Without the second association (no low-score band: low_score = high_score) the frame-20 box
  // is dropped.
  TrackConfig no_second = c;
  no_second.low_score = no_second.high_score;
  Tracker t2(no_second);
  for (int f = 0; f <= 20; ++f) {
    const data::Box a{static_cast<float>(100 + 10 * f), 100, static_cast<float>(140 + 10 * f), 200};
    const auto out = t2.update({{f, a, f == 20 ? 0.3 : 0.9, ""}});
    if (f == 20) EXPECT_TRUE(out.empty());
  }
}

TEST(Tracker, LostTracksEndAfterMaxLostFrames) {
  TrackConfig c;
  c.max_lost = 3;
  c.min_hits = 2;
  Tracker t(c);
  t.update({det(0, 0, 20, 40, 0.9)});
  t.update({det(0, 0, 20, 40, 0.9)});
  for (int k = 0; k < 3; ++k) t.update({});
  ASSERT_EQ(t.tracks().size(), 1u);  // lost for 3 frames: still kept
  EXPECT_EQ(t.tracks()[0].status, TrackStatus::kLost);
  // Found again on the 4th frame: the same id.
  auto out = t.update({det(0, 0, 20, 40, 0.9)});
  ASSERT_EQ(out.size(), 1u);
  EXPECT_EQ(out[0].track_id, 1);
  for (int k = 0; k < 4; ++k) t.update({});
  EXPECT_TRUE(t.tracks().empty());  // lost for 4 > 3 frames: ended
  out = t.update({det(0, 0, 20, 40, 0.9)});
  out = t.update({det(0, 0, 20, 40, 0.9)});
  ASSERT_EQ(out.size(), 1u);
  EXPECT_EQ(out[0].track_id, 2);  // a new track, a new id
}

TEST(Tracker, ClassAwareAssociationKeepsTypesApart) {
  TrackConfig c;
  Tracker t(c);
  t.update({det(0, 0, 20, 40, 0.9, "person")});
  const auto out = t.update({det(0, 0, 20, 40, 0.9, "bicycle")});
  // The bicycle does not continue the person's track; it is a tentative birth, not reported yet.
  EXPECT_TRUE(out.empty());
  EXPECT_EQ(t.tracks().size(), 2u);
}

TEST(Tracker, TwoTrackersNeverShareIds) {
  Tracker a{TrackConfig{}}, b{TrackConfig{}};
  EXPECT_EQ(a.update({det(0, 0, 20, 40, 0.9)})[0].track_id, 1);
  EXPECT_EQ(b.update({det(50, 0, 20, 40, 0.9)})[0].track_id, 1);
}

TEST(Tracker, TrackDetectionsRunsEveryFrameAndRowsReadBack) {
  std::vector<data::Detection> dets;
  for (int f : {0, 1, 2, 5, 6}) dets.push_back({f, data::Box{10, 10, 30, 50}, 0.8, ""});
  const auto rows = track_detections(dets, TrackConfig{});
  ASSERT_EQ(rows.size(), 5u);
  for (const auto& r : rows) EXPECT_EQ(r.track_id, 1);  // frames 3-4 missing: lost, then found
  const auto back = data::parse_mot(mot_track_rows(rows), "tracks.txt");
  ASSERT_EQ(back.size(), rows.size());
  EXPECT_EQ(back[3].frame, 5);
  EXPECT_NEAR(back[0].box.x1, rows[0].box.x1, 0.01);
}

TEST(Tracker, RefusesInconsistentConfig) {
  TrackConfig c;
  c.low_score = 0.9;
  c.high_score = 0.5;
  EXPECT_THROW(Tracker{c}, toi::Error);
}

}  // namespace
}  // namespace toi::track
