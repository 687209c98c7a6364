// The MOTChallenge metrics on frames built by hand, where every expected number is written out,
// and on the real 2D MOT 2015 files, where they must reproduce SORT's published devkit table.
#include "eval/mot_metrics.h"

#include <gtest/gtest.h>

#include <chrono>
#include <string>
#include <vector>

#include "core/error.h"
#include "core/text.h"
#include "data/parsers.h"
#include "test_util.h"

namespace toi::eval {
namespace {

// A 10 x 10 box with its left edge at x (top 0). Two such boxes shifted by s along x overlap
// with IoU (10 - s) / (10 + s): 1 at s = 0, 2/3 at s = 2, 7/13 at s = 3, 0 from s = 10.
MotBox box(int frame, int id, double x) { return MotBox{frame, id, x, 0, 10, 10}; }

TEST(MotIou, ShiftedSquares) {
  EXPECT_DOUBLE_EQ(box_iou(box(0, 1, 0), box(0, 2, 0)), 1.0);
  EXPECT_DOUBLE_EQ(box_iou(box(0, 1, 0), box(0, 2, 2)), 80.0 / 120.0);
  EXPECT_DOUBLE_EQ(box_iou(box(0, 1, 0), box(0, 2, 3)), 70.0 / 130.0);
  EXPECT_DOUBLE_EQ(box_iou(box(0, 1, 0), box(0, 2, 10)), 0.0);
  EXPECT_DOUBLE_EQ(box_iou(MotBox{0, 1, 0, 0, 0, 0}, MotBox{0, 2, 0, 0, 0, 0}), 0.0);  // empty
}

// Three frames, two objects far apart: A (id 1) at x = 0, B (id 2) at x = 100.
//   frame 0: track 1 on A, track 2 on B, track 3 alone at x = 300      -> 2 matches, 1 FP
//   frame 1: track 1 on A, nothing on B                                -> 1 match, 1 miss
//   frame 2: track 4 on A shifted by 2 (IoU 2/3), track 2 on B again   -> 2 matches;
//            A changes from track 1 to 4 (an ID switch), B was untracked in frame 1 and is
//            tracked again (a fragmentation; same track 2, so no switch)
std::vector<MotBox> three_frames_gt() {
  return {box(0, 1, 0), box(0, 2, 100), box(1, 1, 0), box(1, 2, 100), box(2, 1, 0), box(2, 2, 100)};
}
std::vector<MotBox> three_frames_tracks() {
  return {box(0, 1, 0), box(0, 2, 100), box(0, 3, 300), box(1, 1, 0), box(2, 4, 2), box(2, 2, 100)};
}

TEST(MotFrames, ThreeFramesEvents) {
  const auto frames = match_frames(three_frames_gt(), three_frames_tracks());
  ASSERT_EQ(frames.size(), 3u);
  ASSERT_EQ(frames[0].matches.size(), 2u);
  EXPECT_EQ(frames[0].matches[0].gt_id, 1);
  EXPECT_EQ(frames[0].matches[0].track_id, 1);
  EXPECT_EQ(frames[0].matches[1].gt_id, 2);
  EXPECT_EQ(frames[0].matches[1].track_id, 2);
  EXPECT_EQ(frames[0].false_positives, std::vector<int>({3}));
  EXPECT_TRUE(frames[0].misses.empty());
  ASSERT_EQ(frames[1].matches.size(), 1u);
  EXPECT_EQ(frames[1].misses, std::vector<int>({2}));
  EXPECT_TRUE(frames[1].false_positives.empty());
  ASSERT_EQ(frames[2].matches.size(), 2u);
  EXPECT_EQ(frames[2].matches[0].track_id, 4);
  EXPECT_TRUE(frames[2].matches[0].id_switch);
  EXPECT_DOUBLE_EQ(frames[2].matches[0].iou, 2.0 / 3.0);
  EXPECT_EQ(frames[2].matches[1].track_id, 2);
  EXPECT_FALSE(frames[2].matches[1].id_switch);
}

TEST(MotMetricsOf, ThreeFramesWrittenOut) {
  const MotMetrics m = evaluate_mot_sequence("three", three_frames_gt(), three_frames_tracks());
  const MotCounts& c = m.counts;
  EXPECT_EQ(c.events.frames, 3);
  EXPECT_EQ(c.events.gt_boxes, 6);
  EXPECT_EQ(c.events.track_boxes, 6);
  EXPECT_EQ(c.events.matches, 5);
  EXPECT_EQ(c.events.false_positives, 1);  // track 3 in frame 0
  EXPECT_EQ(c.events.misses, 1);           // B in frame 1
  EXPECT_EQ(c.events.id_switches, 1);      // A: track 1 -> 4 in frame 2
  EXPECT_EQ(c.fragmentations, 1);          // B: tracked, untracked, tracked
  // A tracked 3 of 3 frames (MT), B 2 of 3 (67 %: PT).
  EXPECT_EQ(c.coverage.gt_trajectories, 2);
  EXPECT_EQ(c.coverage.mostly_tracked, 1);
  EXPECT_EQ(c.coverage.partially_tracked, 1);
  EXPECT_EQ(c.coverage.mostly_lost, 0);
  EXPECT_NEAR(m.mota, 100.0 * (1.0 - (1.0 + 1.0 + 1.0) / 6.0), 1e-9);  // 50
  EXPECT_NEAR(m.motp, 100.0 * (4.0 + 2.0 / 3.0) / 5.0, 1e-9);          // 93.3
  EXPECT_NEAR(m.recall, 100.0 * 5.0 / 6.0, 1e-9);
  EXPECT_NEAR(m.precision, 100.0 * 5.0 / 6.0, 1e-9);
  EXPECT_NEAR(m.far, 1.0 / 3.0, 1e-12);
  // Identity: A <-> track 1 (frames 0, 1), B <-> track 2 (frames 0, 2); tracks 3 and 4 unmatched.
  // IDTP 4 of 6 object boxes and 6 track boxes.
  EXPECT_EQ(c.identity.idtp, 4);
  EXPECT_EQ(c.identity.idfn, 2);
  EXPECT_EQ(c.identity.idfp, 2);
  EXPECT_NEAR(m.idf1, 100.0 * 8.0 / 12.0, 1e-9);
  EXPECT_NEAR(m.idp, 100.0 * 4.0 / 6.0, 1e-9);
  EXPECT_NEAR(m.idr, 100.0 * 4.0 / 6.0, 1e-9);
}

TEST(MotFrames, PreviousCorrespondenceIsKeptOverABetterOverlap) {
  // Frame 0: A matched to track 1. Frame 1: track 1 drifted by 2 (IoU 2/3), track 2 lies exactly
  // on A. The devkit keeps A <-> 1 (still IoU >= 0.5): track 2 is a false positive, no switch.
  const auto frames =
      match_frames({box(0, 1, 0), box(1, 1, 0)}, {box(0, 1, 0), box(1, 1, 2), box(1, 2, 0)});
  ASSERT_EQ(frames[1].matches.size(), 1u);
  EXPECT_EQ(frames[1].matches[0].track_id, 1);
  EXPECT_FALSE(frames[1].matches[0].id_switch);
  EXPECT_EQ(frames[1].false_positives, std::vector<int>({2}));
}

TEST(MotFrames, AssignmentMaximisesMatchesBeforeIou) {
  // A at x = 0, B at x = 3. Track 1 at 0: IoU 1 with A, 7/13 with B. Track 2 at -3: 7/13 with A,
  // 4/16 with B (no match). Giving track 1 to A (distance 0) would leave one match; the devkit's
  // assignment takes two: 1 <-> B, 2 <-> A (distance 6/13 each).
  const auto frames = match_frames({box(0, 1, 0), box(0, 2, 3)}, {box(0, 1, 0), box(0, 2, -3)});
  ASSERT_EQ(frames[0].matches.size(), 2u);
  EXPECT_EQ(frames[0].matches[0].gt_id, 1);
  EXPECT_EQ(frames[0].matches[0].track_id, 2);
  EXPECT_EQ(frames[0].matches[1].gt_id, 2);
  EXPECT_EQ(frames[0].matches[1].track_id, 1);
  EXPECT_NEAR(count_events(frames).iou_sum, 14.0 / 13.0, 1e-12);
}

TEST(MotFrames, IouBelowHalfIsNoMatch) {
  // Shift 3.5: IoU 6.5 / 13.5 = 0.48 < 0.5: a miss and a false positive.
  const auto c = count_events(match_frames({box(0, 1, 0)}, {box(0, 7, 3.5)}));
  EXPECT_EQ(c.matches, 0);
  EXPECT_EQ(c.misses, 1);
  EXPECT_EQ(c.false_positives, 1);
}

TEST(MotFrames, SwitchAgainstTheLastMatchEvenFramesAgo) {
  // A: frame 0 track 1, frames 1-2 missed (annotated, no track), frame 3 track 2: a switch
  // against the last match (frame 0), and one fragmentation.
  const std::vector<MotBox> gt = {box(0, 1, 0), box(1, 1, 0), box(2, 1, 0), box(3, 1, 0)};
  const auto frames = match_frames(gt, {box(0, 1, 0), box(3, 2, 0)});
  EXPECT_EQ(count_events(frames).id_switches, 1);
  EXPECT_EQ(count_events(frames).misses, 2);
  EXPECT_EQ(count_fragmentations(frames), 1);
}

TEST(MotFrames, NoSwitchWhenTheObjectWasNotAnnotatedInThePreviousFrame) {
  // A annotated in frames 0 and 2 only (frame 1 carries only B, far away): matched to track 1,
  // then to track 2. clearMOTMex counts a switch only when the object is annotated in the
  // previous frame: none here. The fragmentation counts (frame 1 is untracked for A).
  const auto frames =
      match_frames({box(0, 1, 0), box(1, 2, 100), box(2, 1, 0)}, {box(0, 1, 0), box(2, 2, 0)});
  const EventCounts c = count_events(frames);
  EXPECT_EQ(c.id_switches, 0);
  EXPECT_EQ(c.matches, 2);
  EXPECT_EQ(c.misses, 1);  // B
  EXPECT_EQ(count_fragmentations(frames), 1);
}

TEST(MotFrames, SwitchBackIsASwitchToo) {
  // A: track 1, track 2, track 1 in frames 0, 1, 2 (each exact, the other track far away).
  const auto frames = match_frames({box(0, 1, 0), box(1, 1, 0), box(2, 1, 0)},
                                   {box(0, 1, 0), box(1, 2, 0), box(1, 1, 50), box(2, 1, 0)});
  EXPECT_EQ(count_events(frames).id_switches, 2);
  EXPECT_EQ(count_fragmentations(frames), 0);
}

TEST(MotFrames, FragmentsCountOnlyInsideTheTrackedSpan) {
  // A annotated in frames 0-5, tracked in 1, 3 and 4: untracked before the first and after the
  // last tracked frame does not count; the gap at frame 2 does: 1 fragmentation.
  std::vector<MotBox> gt;
  for (int t = 0; t < 6; ++t) gt.push_back(box(t, 1, 0));
  const auto frames = match_frames(gt, {box(1, 5, 0), box(3, 5, 0), box(4, 5, 0)});
  EXPECT_EQ(count_fragmentations(frames), 1);
  EXPECT_EQ(count_events(frames).misses, 3);
}

TEST(MotFrames, TrackBoxesAfterTheLastGroundTruthFrameAreNotScored) {
  const auto frames = match_frames({box(0, 1, 0)}, {box(0, 1, 0), box(1, 1, 0), box(5, 2, 0)});
  EXPECT_EQ(frames.size(), 1u);
  EXPECT_EQ(count_events(frames).false_positives, 0);
  // Before the first ground-truth frame they are scored (false positives).
  EXPECT_EQ(count_events(match_frames({box(2, 1, 0)}, {box(0, 9, 0)})).false_positives, 1);
}

TEST(MotFrames, BadBoxesAreRefusedWithTheirOrigin) {
  MotOptions options;
  options.tracks_origin = "sort.txt";
  try {
    match_frames({box(0, 1, 0)}, {box(0, 4, 0), box(0, 4, 5)}, options);
    FAIL() << "expected toi::Error";
  } catch (const Error& e) {
    EXPECT_EQ(e.file(), "sort.txt");
    EXPECT_NE(std::string(e.what()).find("id 4 has two boxes in frame 0"), std::string::npos);
  }
  EXPECT_THROW(match_frames({box(-1, 1, 0)}, {}), Error);
  EXPECT_THROW(match_frames({MotBox{0, 1, 0, 0, -1, 10}}, {}), Error);
}

// One object annotated in `annotated` frames, tracked (exactly) in the first `tracked` of them.
Coverage coverage_of(int annotated, int tracked) {
  std::vector<MotBox> gt, tracks;
  for (int t = 0; t < annotated; ++t) gt.push_back(box(t, 1, 0));
  for (int t = 0; t < tracked; ++t) tracks.push_back(box(t, 1, 0));
  return trajectory_coverage(match_frames(gt, tracks));
}

TEST(MotCoverage, Boundaries) {
  // Mostly lost below 20 %, partially tracked from 20 % up to and including 80 % (the devkit's
  // `<= 0.8`), mostly tracked above 80 %.
  EXPECT_EQ(coverage_of(10, 0).mostly_lost, 1);
  EXPECT_EQ(coverage_of(10, 1).mostly_lost, 1);        // 10 %
  EXPECT_EQ(coverage_of(10, 2).partially_tracked, 1);  // 20 %
  EXPECT_EQ(coverage_of(10, 5).partially_tracked, 1);  // 50 %
  EXPECT_EQ(coverage_of(10, 8).partially_tracked, 1);  // 80 %
  EXPECT_EQ(coverage_of(10, 9).mostly_tracked, 1);     // 90 %
  EXPECT_EQ(coverage_of(5, 4).partially_tracked, 1);   // 80 %
  EXPECT_EQ(coverage_of(5, 5).mostly_tracked, 1);      // 100 %
  EXPECT_EQ(coverage_of(9, 1).mostly_lost, 1);         // 11 %
  EXPECT_EQ(coverage_of(9, 2).partially_tracked, 1);   // 22 %
  const Coverage c = coverage_of(10, 9);
  EXPECT_EQ(c.gt_trajectories, 1);
  EXPECT_EQ(c.mostly_tracked + c.partially_tracked + c.mostly_lost, 1);
}

TEST(MotIdentity, OptimalNotGreedyMatching) {
  // A (id 1) annotated in frames 0-4 at x = 0, B (id 2) in frames 3-4 at x = 100.
  // Track 1: on A in frames 0-2, on B in frames 3-4 (5 boxes). Track 2: on A in frames 3-4.
  // Overlaps: A-1 3, A-2 2, B-1 2, B-2 0. Greedy (A takes its best, track 1) gives IDTP 3 + 0;
  // the optimum pairs A-2 and B-1: IDTP 4, IDFN 7 - 4, IDFP 7 - 4, IDF1 8 / 14.
  const std::vector<MotBox> gt = {box(0, 1, 0), box(1, 1, 0),   box(2, 1, 0),  box(3, 1, 0),
                                  box(4, 1, 0), box(3, 2, 100), box(4, 2, 100)};
  const std::vector<MotBox> tracks = {box(0, 1, 0),   box(1, 1, 0), box(2, 1, 0), box(3, 1, 100),
                                      box(4, 1, 100), box(3, 2, 0), box(4, 2, 0)};
  const IdentityCounts id = identity_counts(gt, tracks);
  EXPECT_EQ(id.idtp, 4);
  EXPECT_EQ(id.idfn, 3);
  EXPECT_EQ(id.idfp, 3);
  const MotMetrics m = evaluate_mot_sequence("ab", gt, tracks);
  EXPECT_NEAR(m.idf1, 100.0 * 8.0 / 14.0, 1e-9);
  EXPECT_NEAR(m.idp, 100.0 * 4.0 / 7.0, 1e-9);
  EXPECT_NEAR(m.idr, 100.0 * 4.0 / 7.0, 1e-9);
  // CLEAR MOT on the same frames: A keeps track 1 in frames 0-2; in frame 3 track 1 has left A
  // (IoU 0), so A <-> 2 (a switch) and B <-> 1 (B's first match, no switch); frame 4 keeps both.
  EXPECT_EQ(m.counts.events.id_switches, 1);
  EXPECT_EQ(m.counts.events.matches, 7);
  EXPECT_EQ(m.counts.fragmentations, 0);
}

TEST(MotIdentity, TrackWithoutOverlapStaysUnmatched) {
  const IdentityCounts id = identity_counts({box(0, 1, 0), box(1, 1, 0)}, {box(0, 5, 50)});
  EXPECT_EQ(id.idtp, 0);
  EXPECT_EQ(id.idfn, 2);
  EXPECT_EQ(id.idfp, 1);
}

TEST(MotOverall, CountsAreSummedAndRatiosRecomputed) {
  // Sequence 1: the three frames above (MOTA 50, 6 gt boxes). Sequence 2: one object, 2 frames,
  // never tracked, one false positive: FN 2, FP 1, MOTA 1 - 3/2 = -50.
  const MotMetrics s1 = evaluate_mot_sequence("one", three_frames_gt(), three_frames_tracks());
  const MotMetrics s2 = evaluate_mot_sequence("two", {box(0, 1, 0), box(1, 1, 0)}, {box(1, 8, 60)});
  EXPECT_NEAR(s2.mota, -50.0, 1e-9);
  const MotMetrics all = overall_mot_metrics({s1, s2});
  EXPECT_EQ(all.name, "OVERALL");
  EXPECT_EQ(all.counts.events.gt_boxes, 8);
  EXPECT_EQ(all.counts.events.false_positives, 2);
  EXPECT_EQ(all.counts.events.misses, 3);
  EXPECT_EQ(all.counts.events.id_switches, 1);
  EXPECT_EQ(all.counts.events.frames, 5);
  EXPECT_EQ(all.counts.coverage.gt_trajectories, 3);
  EXPECT_EQ(all.counts.coverage.mostly_lost, 1);
  EXPECT_NEAR(all.mota, 100.0 * (1.0 - (3.0 + 2.0 + 1.0) / 8.0), 1e-9);  // 25, not the mean 0
  EXPECT_NEAR(all.recall, 100.0 * 5.0 / 8.0, 1e-9);
  EXPECT_NEAR(all.precision, 100.0 * 5.0 / 7.0, 1e-9);
  EXPECT_NEAR(all.motp, 100.0 * (4.0 + 2.0 / 3.0) / 5.0, 1e-9);
  // IDTP 4 + 0; object boxes 6 + 2, track boxes 6 + 1.
  EXPECT_EQ(all.counts.identity.idtp, 4);
  EXPECT_NEAR(all.idf1, 100.0 * 8.0 / 15.0, 1e-9);
}

TEST(MotOverall, EmptyInputGivesZeros) {
  const MotMetrics m = evaluate_mot_sequence("empty", {}, {});
  EXPECT_EQ(m.counts.events.frames, 0);
  EXPECT_EQ(m.mota, 0.0);
  EXPECT_EQ(m.idf1, 0.0);
  const MotMetrics fp_only = evaluate_mot_sequence("fp", {}, {box(0, 1, 0)});
  EXPECT_EQ(fp_only.counts.events.false_positives, 1);
  EXPECT_EQ(fp_only.precision, 0.0);
}

TEST(MotTable, RowsThenOverall) {
  const MotMetrics s1 = evaluate_mot_sequence("KITTI-17", three_frames_gt(), three_frames_tracks());
  const std::string table = mot_table({s1});
  const std::string header =
      "sequence   IDF1    IDP    IDR   Rcll   Prcn    GT    MT    PT    ML      FP      FN   IDs "
      "   FM   MOTA   MOTP\n";
  const std::string row =
      "KITTI-17   66.7   66.7   66.7   83.3   83.3     2     1     1     0       1       1     1 "
      "    1   50.0   93.3\n";
  const std::string overall =
      "OVERALL    66.7   66.7   66.7   83.3   83.3     2     1     1     0       1       1     1 "
      "    1   50.0   93.3\n";
  EXPECT_EQ(table, header + row + overall);
}

// ---- the real files --------------------------------------------------------------------------

std::vector<MotBox> read_mot_boxes(const std::string& path) {
  std::vector<MotBox> boxes;
  for (const auto& r : data::parse_mot(read_file(path), path))
    boxes.push_back(MotBox{r.frame, r.track_id, r.box.x1, r.box.y1, r.box.width(), r.box.height()});
  return boxes;
}

MotMetrics evaluate_real_sequence(const std::string& name) {
  const std::string dir = test::shared_data_dir() + "/mot15/" + name;
  return evaluate_mot_sequence(name, read_mot_boxes(dir + "/gt/gt.txt"),
                               read_mot_boxes(dir + "/sort.txt"));
}

// SORT's published devkit row of a sequence (its README; ../shared/data/README.md).
struct PublishedRow {
  double recall, precision;
  int gt, mt, pt, ml, fp, fn, ids, fm;
  double mota, motp, idf1;
};

void expect_published(const MotMetrics& m, const PublishedRow& p) {
  const MotCounts& c = m.counts;
  EXPECT_EQ(c.coverage.gt_trajectories, p.gt) << m.name;
  EXPECT_EQ(c.coverage.mostly_tracked, p.mt) << m.name;
  EXPECT_EQ(c.coverage.partially_tracked, p.pt) << m.name;
  EXPECT_EQ(c.coverage.mostly_lost, p.ml) << m.name;
  EXPECT_EQ(c.events.false_positives, p.fp) << m.name;
  EXPECT_EQ(c.events.misses, p.fn) << m.name;
  EXPECT_EQ(c.events.id_switches, p.ids) << m.name;
  EXPECT_EQ(c.fragmentations, p.fm) << m.name;
  EXPECT_NEAR(m.recall, p.recall, 0.1) << m.name;
  EXPECT_NEAR(m.precision, p.precision, 0.1) << m.name;
  EXPECT_NEAR(m.mota, p.mota, 0.1) << m.name;
  EXPECT_NEAR(m.motp, p.motp, 0.1) << m.name;
  EXPECT_NEAR(m.idf1, p.idf1, 0.1) << m.name;
}

// FM on ETH-Sunnyday is 54, the published figure, by the devkit's rule (count_fragmentations):
// frames inside an object's tracked span whose ground-truth row has flag 0 (dropped, so the
// object is not annotated there) count as untracked. ETH-Sunnyday has such gaps (objects 8, 24,
// 27, 29), and three of them fall between tracked frames: 54. Looking only at the annotated
// frames, as py-motmetrics does, gives 51. KITTI-17 has no such gap: 16 either way.
// Every other count is the same under both tools' ID-switch and MT rules on these files (no
// object is tracked in exactly 80 % of its frames).
TEST(RealDataMot, SortOnKitti17AndEthSunnydayReproducesThePublishedTable) {
  TOI_REQUIRE_SHARED_DATA();
  const MotMetrics kitti = evaluate_real_sequence("KITTI-17");
  const MotMetrics eth = evaluate_real_sequence("ETH-Sunnyday");
  std::cout << mot_table({kitti, eth});
  expect_published(kitti, {67.1, 92.3, 9, 1, 8, 0, 38, 225, 9, 16, 60.2, 72.3, 71.1});
  expect_published(eth, {77.5, 81.9, 30, 11, 16, 3, 319, 418, 22, 54, 59.1, 74.4, 72.4});
}

// Venice-2 (30 fps, a crowded square) is the third sequence SORT published a row for (its
// README); IDF1 32.4 by the same identity matching.
TEST(RealDataMot, SortOnVenice2ReproducesThePublishedRow) {
  TOI_REQUIRE_SHARED_DATA();
  const MotMetrics venice = evaluate_real_sequence("Venice-2");
  std::cout << mot_table({venice});
  expect_published(venice, {42.5, 64.8, 26, 7, 9, 10, 1650, 4109, 57, 106, 18.6, 73.4, 32.4});
}

// SORT published no row for ETH-Bahnhof, PETS09-S2L1 and ADL-Rundle-6: these are sort.txt scored
// by the devkit's rules, the table of ../shared/data/README.md.
TEST(RealDataMot, SortOnTheOtherThreeSequencesMatchesTheDataReadme) {
  TOI_REQUIRE_SHARED_DATA();
  const MotMetrics bahnhof = evaluate_real_sequence("ETH-Bahnhof");
  const MotMetrics pets = evaluate_real_sequence("PETS09-S2L1");
  const MotMetrics adl = evaluate_real_sequence("ADL-Rundle-6");
  std::cout << mot_table({bahnhof, pets, adl});
  expect_published(bahnhof, {64.9, 77.4, 171, 51, 63, 57, 1024, 1903, 67, 159, 44.7, 74.3, 60.9});
  expect_published(pets, {75.0, 87.4, 19, 8, 11, 0, 485, 1119, 102, 190, 61.9, 67.7, 35.1});
  expect_published(adl, {57.5, 76.2, 24, 7, 15, 2, 898, 2128, 75, 98, 38.1, 74.9, 43.4});
}

}  // namespace
}  // namespace toi::eval
