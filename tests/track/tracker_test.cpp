#include "track/tracker.h"

#include <gtest/gtest.h>

#include <cmath>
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
    if (f >= 4) {
      EXPECT_EQ(out[1].track_id, 2);
    }
  }
}

TEST(Tracker, AConstructedSceneWithACrossingAnOcclusionAndALowScoreBox) {
  // Two pedestrians walk towards each other along one row (A from the left, B from the right),
  // pass at frame 10 and go on; B is hidden from frame 14 to 17 (no detection), then seen again;
  // at frame 20 A's box comes with score 0.3 (partly occluded): only the second association
  // (low-score detections against tracks still unmatched) keeps A's track alive and reported.
  TrackConfig c;
  c.report_quantile = 0;  // report the low-score match (the default report threshold would hide it)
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
    if (f == 20) {
      EXPECT_TRUE(out.empty());
    }
  }
}

TEST(Tracker, LostTracksEndAfterMaxLostFrames) {
  TrackConfig c;
  c.max_lost = 3;
  c.max_lost_s = 0;  // frames, not seconds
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
  for (auto bad : {&TrackConfig::measurement_noise, &TrackConfig::aspect_noise, &TrackConfig::aspect_measurement_noise}) {
    TrackConfig n;
    n.*bad = 0;
    EXPECT_THROW(Tracker{n}, toi::Error);
  }
  TrackConfig f;
  f.noise_fps = -1;
  EXPECT_THROW(Tracker{f}, toi::Error);
}

TEST(Tracker, MaxLostInSecondsScalesWithTheFrameRate) {
  TrackConfig c;
  c.max_lost_s = 1.5;
  c.fps = 30;
  EXPECT_EQ(max_lost_frames(c), 45);
  c.fps = 0;  // unknown: KITTI's 10
  EXPECT_EQ(max_lost_frames(c), 15);
  c.max_lost_s = 0;  // the old rule: track.max_lost frames at any rate
  c.max_lost = 7;
  c.fps = 30;
  EXPECT_EQ(max_lost_frames(c), 7);
  // And the tracker keeps a lost track that long: 0.2 s at 20 fps = 4 frames.
  TrackConfig short_life;
  short_life.min_hits = 1;
  short_life.max_lost_s = 0.2;
  short_life.fps = 20;
  Tracker t(short_life);
  t.update({det(0, 0, 20, 40, 0.9)});
  for (int k = 0; k < 4; ++k) t.update({});
  EXPECT_EQ(t.tracks().size(), 1u);
  t.update({});
  EXPECT_TRUE(t.tracks().empty());
}

// An object walks right 10 px a frame, then stops while it is hidden 5 frames: the prediction
// runs on 50 px past it (no overlap with a 20 px box). Matching against the prediction starts a
// new track; OC-SORT's recovery (the last observed box) gives it back its id.
TEST(Tracker, ObservationCentricRecoveryFindsAStoppedObjectWhereItWasLastSeen) {
  auto run = [](bool recovery) {
    TrackConfig c;
    c.min_hits = 1;
    c.oc_recovery = recovery;
    Tracker t(c);
    std::set<int> ids;
    for (int f = 0; f < 10; ++f)
      for (const auto& o : t.update({det(10.0f * f, 0, 20, 40, 0.9)})) ids.insert(o.track_id);
    for (int f = 0; f < 5; ++f) t.update({});
    for (int f = 0; f < 3; ++f)
      for (const auto& o : t.update({det(90, 0, 20, 40, 0.9)})) ids.insert(o.track_id);
    return ids.size();
  };
  EXPECT_EQ(run(false), 2u);
  EXPECT_EQ(run(true), 1u);
}

// An object walks right 5 px a frame, then 1 px a frame while hidden 6 frames; the box is wide,
// so the drifted prediction still overlaps. OC-SORT's re-update learns the velocity from the
// boxes interpolated over the gap: after the match the filter's velocity is nearer the new 1 px.
TEST(Tracker, ObservationCentricReupdateLearnsTheMotionOverTheGap) {
  auto velocity_after_gap = [](bool reupdate) {
    TrackConfig c;
    c.min_hits = 1;
    c.match_iou = 0.2;
    c.max_lost_s = 1;  // the 6-frame gap must not end the track
    c.oc_reupdate = reupdate;
    Tracker t(c);
    float x = 0;
    for (int f = 0; f < 15; ++f, x += 5) t.update({det(x, 0, 100, 100, 0.9)});
    for (int f = 0; f < 6; ++f) t.update({}), x += 1;
    t.update({det(x, 0, 100, 100, 0.9)});
    EXPECT_EQ(t.tracks().size(), 1u);
    return t.tracks()[0].state.mean[4];
  };
  const double plain = velocity_after_gap(false), oru = velocity_after_gap(true);
  EXPECT_LT(std::fabs(oru - 1.0), std::fabs(plain - 1.0)) << "plain " << plain << ", re-update " << oru;
  EXPECT_LT(oru, 5.0);  // below the 5 px a frame of before the gap
}

// A track walking right meets two boxes: B (5 px below the prediction) overlaps it a little more
// than A (6 px ahead, along the motion). By IoU alone the track takes B; with OC-SORT's direction
// term (weight 2) it takes A.
TEST(Tracker, ObservationCentricDirectionPrefersTheBoxAlongTheMotion) {
  auto taken_x = [](double weight) {
    TrackConfig c;
    c.min_hits = 1;
    c.fuse_score = false;
    c.oc_direction_weight = weight;
    Tracker t(c);
    for (int f = 0; f < 12; ++f) t.update({det(10.0f * f, 100, 40, 40, 0.9)});
    const float predicted = 120;
    t.update({det(predicted + 6, 100, 40, 40, 0.9), det(predicted, 105, 40, 40, 0.9)});
    for (const auto& tr : t.tracks())
      if (tr.id == 1) return tr.detection.x1;
    return -1.0f;
  };
  EXPECT_FLOAT_EQ(taken_x(0), 120);
  EXPECT_FLOAT_EQ(taken_x(2), 126);
}

// One object, its detection's score 0.9 but 0.5 in frames 5-7: with report_score 0.8 those
// three frames are not reported, yet the track lives on through them and keeps its id.
TEST(Tracker, ReportScoreHidesLowScoreMatchesButKeepsTheTrack) {
  auto run = [](double report_score) {
    TrackConfig c;
    c.min_hits = 1;
    c.high_score = 0.4;
    c.report_quantile = 0;
    c.report_score = report_score;
    Tracker t(c);
    std::vector<int> reported;
    std::set<int> ids;
    for (int f = 0; f < 12; ++f) {
      const auto out = t.update({det(5.0f * f, 0, 20, 40, f >= 5 && f <= 7 ? 0.5 : 0.9)});
      for (const auto& o : out) reported.push_back(f), ids.insert(o.track_id);
    }
    EXPECT_EQ(ids.size(), 1u);
    return reported.size();
  };
  EXPECT_EQ(run(0), 12u);
  EXPECT_EQ(run(0.8), 9u);
}

// The running quantile of the scores seen: 0.01 ... 1.00 once each, in 1,000 bins.
TEST(Tracker, ScoreQuantileOfTheScoresSeen) {
  ScoreQuantile q;
  EXPECT_DOUBLE_EQ(q.quantile(0.5), 0);
  for (int k = 1; k <= 100; ++k) q.add(k / 100.0 - 0.0005);  // inside bin 10k - 1
  EXPECT_NEAR(q.quantile(0.1), 0.109, 1e-9);  // more than 10 scores seen by bin 109 (the 11th, 0.1095)
  EXPECT_NEAR(q.quantile(0.5), 0.509, 1e-9);
  EXPECT_NEAR(q.quantile(0), 0.009, 1e-9);   // the lowest score's bin
  q.add(7.0);                                // clamped to the top bin
  EXPECT_NEAR(q.quantile(0.999), 0.999, 1e-9);
}

// A tracker that starts and reports a track from any box scoring 0.2 or more, behind the report
// quantile q (the quantile tests).
TrackConfig quantile_config(double q) {
  TrackConfig c;
  c.min_hits = 1;
  c.high_score = 0.2;
  c.new_track_score = 0.2;
  c.report_quantile = q;
  return c;
}

// With track.report_quantile 0.5 over a stream whose detections score 0.3 (a false positive
// far away) and 0.9 (the object), only the object's matches are reported.
TEST(Tracker, ReportQuantileHidesTheLowerScoresOfTheStream) {
  Tracker t(quantile_config(0.5));
  std::set<double> reported_scores;
  for (int f = 0; f < 10; ++f)
    for (const auto& o : t.update({det(5.0f * f, 0, 20, 40, 0.9), det(500, 0, 20, 40, 0.3)}))
      reported_scores.insert(o.score);
  EXPECT_EQ(reported_scores, std::set<double>{0.9});
  EXPECT_EQ(t.stats().hidden_by_score, 10);  // the far box in every frame: half the scores seen are 0.9
}

// The cap of the report threshold (track.report_always_score): a stream of confident detections,
// six objects at 0.99 and one at 0.92. Its 20 % quantile is 0.99's bin, so alone it hides the
// 0.92 object in every frame; with the cap at 0.9 that object is reported, also over an absolute
// report_score of 0.95, and a cap above its score (0.95) changes nothing.
TEST(Tracker, ReportAlwaysScoreCapsTheReportThreshold) {
  auto reported = [](double cap, double report_score) {
    TrackConfig c = quantile_config(0.2);
    c.report_always_score = cap;
    c.report_score = report_score;
    Tracker t(c);
    std::multiset<double> scores;
    for (int f = 0; f < 10; ++f) {
      std::vector<data::Detection> dets = {det(5.0f * f, 300, 20, 40, 0.92)};
      for (int k = 0; k < 6; ++k) dets.push_back(det(100.0f * k, 0, 20, 40, 0.99));
      for (const auto& o : t.update(dets)) scores.insert(o.score);
    }
    return std::make_pair(scores.count(0.99), scores.count(0.92));
  };
  EXPECT_EQ(reported(0, 0), std::make_pair(size_t{60}, size_t{0}));
  EXPECT_EQ(reported(0.9, 0), std::make_pair(size_t{60}, size_t{10}));
  EXPECT_EQ(reported(0.95, 0), std::make_pair(size_t{60}, size_t{0}));
  EXPECT_EQ(reported(0.9, 0.95), std::make_pair(size_t{60}, size_t{10}));
  TrackConfig bad;
  bad.report_always_score = 1.5;
  EXPECT_THROW(Tracker{bad}, toi::Error);
}

// The exemption of confident tracks (track.report_keep_quantile): object A scores 0.95, object B
// 0.5, both dip to 0.3 in frames 6-8; four other objects score 0.9 throughout. The stream's 20 %
// quantile (report_quantile) then sits at 0.9, above both dips: alone it hides them. With
// report_keep_quantile 0.6 as well, A's first dip frame is reported (its earlier matches average
// 0.95, above the stream's 60 % quantile, 0.9) and B's is not (0.5); from the second, the dip has
// brought A's mean down to 0.86 and A is hidden too.
TEST(Tracker, ReportKeepQuantileReportsAConfidentTracksLowScores) {
  auto reported_in_dip = [](double keep) {
    TrackConfig c = quantile_config(0.2);
    c.report_keep_quantile = keep;
    Tracker t(c);
    int a = 0, b = 0;  // frames of the dip in which A, B were reported
    for (int f = 0; f < 12; ++f) {
      const bool dip = f >= 6 && f <= 8;
      std::vector<data::Detection> dets = {det(5.0f * f, 0, 20, 40, dip ? 0.3 : 0.95),
                                           det(5.0f * f, 300, 20, 40, dip ? 0.3 : 0.5)};
      for (int k = 0; k < 4; ++k) dets.push_back(det(600.0f + 100 * k, 150, 20, 40, 0.9));
      for (const auto& o : t.update(dets)) {
        if (!dip || o.box.x1 > 500) continue;
        (o.box.y1 < 150 ? a : b) += 1;
      }
    }
    return std::make_pair(a, b);
  };
  EXPECT_EQ(reported_in_dip(0), std::make_pair(0, 0));
  EXPECT_EQ(reported_in_dip(0.6), std::make_pair(1, 0));
}

// The warning when the threshold keeps back most boxes: a detector whose scores sit at 0.5.
TEST(Tracker, ReportScoreWarnsWhenItHidesMostBoxes) {
  TrackConfig c;
  c.min_hits = 1;
  c.report_score = 0.8;
  std::vector<data::Detection> dets;
  for (int f = 0; f < 20; ++f) dets.push_back({f, data::Box{5.0f * f, 0, 5.0f * f + 20, 40}, f < 2 ? 0.9 : 0.5, ""});
  TrackStats stats;
  EXPECT_EQ(track_detections(dets, c, {}, &stats).size(), 2u);
  EXPECT_EQ(stats.matched, 20);
  EXPECT_EQ(stats.hidden_by_score, 18);
  const std::string w = report_score_warning(stats, c);
  EXPECT_NE(w.find("18 of the 20"), std::string::npos) << w;
  EXPECT_NE(w.find("track.report_score=0"), std::string::npos) << w;
  c.report_score = 0.4;
  EXPECT_EQ(track_detections(dets, c, {}, &stats).size(), 20u);
  EXPECT_TRUE(report_score_warning(stats, c).empty());
}

// A walker's box keeps its height while its width swings between 16 and 24 px (aspect 0.2 to
// 0.3, legs apart and together): with ByteTrack's aspect noise the filtered width lags the swing;
// ten times the process noise (track.aspect_noise) follows it.
TEST(Tracker, AspectNoiseLetsTheFilteredBoxFollowAChangingWidth) {
  auto mean_width_error = [](double aspect_noise) {
    TrackConfig c;
    c.min_hits = 1;
    c.report_box = "filtered";
    c.aspect_noise = aspect_noise;
    Tracker t(c);
    double error = 0;
    for (int f = 0; f < 40; ++f) {
      const float w = f % 8 < 4 ? 16 : 24;
      const auto out = t.update({det(100, 100, w, 80, 0.9)});
      if (f >= 10 && !out.empty()) error += std::fabs(out[0].box.width() - w);
    }
    return error / 30;
  };
  const double bytetrack = mean_width_error(0.01), loose = mean_width_error(0.1);
  EXPECT_LT(loose, 0.5 * bytetrack) << "aspect_noise 0.01: " << bytetrack << " px, 0.1: " << loose << " px";
}

TEST(Tracker, InterpolateFillsShortGapsOnly) {
  std::vector<data::MotRow> rows = {{0, 1, data::Box{0, 0, 10, 10}, 0.9}, {3, 1, data::Box{30, 0, 40, 10}, 0.6},
                                    {10, 1, data::Box{30, 0, 40, 10}, 0.9}, {1, 2, data::Box{5, 5, 9, 9}, 0.5}};
  const auto out = interpolate_gaps(rows, 2);
  ASSERT_EQ(out.size(), 6u);  // frames 1 and 2 of track 1 filled; its 6-frame gap is not
  EXPECT_EQ(out[1].frame, 1);
  EXPECT_EQ(out[1].track_id, 1);
  EXPECT_FLOAT_EQ(out[1].box.x1, 10);
  EXPECT_DOUBLE_EQ(out[1].conf, 0.6);
  EXPECT_EQ(out[2].track_id, 2);  // sorted by frame, then id
  EXPECT_FLOAT_EQ(out[3].box.x2, 30);
  EXPECT_EQ(interpolate_gaps(rows, 0).size(), rows.size());
}

}  // namespace
}  // namespace toi::track
