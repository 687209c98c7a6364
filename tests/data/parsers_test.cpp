// Parsers on hand-written text: the good cases and every malformed case of each format.
#include "data/parsers.h"
#include "data/rule_labels.h"

#include <gtest/gtest.h>

#include <fstream>
#include <functional>

#include "core/error.h"
#include "core/text.h"
#include "test_util.h"

namespace toi::data {
namespace {

// Runs `fn`, expects a toi::Error naming `file` and `line` whose message contains `needle`.
void expect_error(const std::function<void()>& fn, const std::string& file, long line,
                  const std::string& needle) {
  try {
    fn();
    ADD_FAILURE() << "expected toi::Error containing '" << needle << "'";
  } catch (const Error& e) {
    EXPECT_EQ(e.file(), file) << e.what();
    EXPECT_EQ(e.line(), line) << e.what();
    EXPECT_NE(std::string(e.what()).find(needle), std::string::npos)
        << "message '" << e.what() << "' lacks '" << needle << "'";
  }
}


// ---- TOI ------------------------------------------------------------------------------
TEST(ParseToi, ReadsRowsAndKeepsDegenerateBoxes) {
  auto rows = parse_toi("0 1 776 166 1240 373 0\n\n3 2 10.5 20 10.5 30 1\r\n", "a.txt");
  ASSERT_EQ(rows.size(), 2u);
  EXPECT_EQ(rows[0].frame, 0);
  EXPECT_EQ(rows[0].obj_id, 1);
  EXPECT_FLOAT_EQ(rows[0].box.x1, 776);
  EXPECT_FLOAT_EQ(rows[0].box.y2, 373);
  EXPECT_EQ(rows[0].label, 0);
  EXPECT_EQ(rows[1].frame, 3);
  EXPECT_EQ(rows[1].label, 1);
  EXPECT_TRUE(rows[1].box.degenerate());
}

TEST(ParseToi, EmptyFileIsZeroRows) {
  EXPECT_TRUE(parse_toi("", "e.txt").empty());
  EXPECT_TRUE(parse_toi("\n  \n", "e.txt").empty());
}

TEST(ParseToi, RefusesMalformedLines) {
  auto toi = [](const char* text) { return [text] { parse_toi(text, "t.txt"); }; };
  expect_error(toi("0 1 1 1 5 5 0\n0 2 1 1 5 5\n"), "t.txt", 2, "expected 7 columns");
  expect_error(toi("0 1 1 1 5 5 0 9\n"), "t.txt", 1, "expected 7 columns");
  expect_error(toi("0 1 1 abc 5 5 0\n"), "t.txt", 1, "y1");
  expect_error(toi("x 1 1 1 5 5 0\n"), "t.txt", 1, "frame");
  expect_error(toi("-1 1 1 1 5 5 0\n"), "t.txt", 1, "non-negative frame");
  expect_error(toi("0 -3 1 1 5 5 0\n"), "t.txt", 1, "non-negative obj_id");
  expect_error(toi("0 1 nan 1 5 5 0\n"), "t.txt", 1, "finite");
  expect_error(toi("0 1 1 1 inf 5 0\n"), "t.txt", 1, "finite");
  expect_error(toi("0 1 1 1 5 5 2\n"), "t.txt", 1, "label in 0..1");
  expect_error(toi("0 1 1 1 5 5 0.5\n"), "t.txt", 1, "label");
  expect_error(toi("0 1 1 1 5 5 0\n\n0 1 2 2 6 6 1\n"), "t.txt", 3, "repeats line 1");
}

// ---- Ohn-Bar --------------------------------------------------------------------------
TEST(ParseOhnBar, ReadsRowsInScientificNotation) {
  auto rows = parse_ohnbar("10 4 4.127367e+02 1.700727e+02 8.613915e+01 4.343489e+01 3\n", "o.txt");
  ASSERT_EQ(rows.size(), 1u);
  EXPECT_EQ(rows[0].frame, 10);
  EXPECT_EQ(rows[0].obj_id, 4);
  EXPECT_NEAR(rows[0].x, 412.7367, 1e-3);
  EXPECT_NEAR(rows[0].h, 43.43489, 1e-4);
  EXPECT_EQ(rows[0].rank, 3);
  EXPECT_TRUE(parse_ohnbar("", "o.txt").empty());
}

TEST(ParseOhnBar, RefusesMalformedLines) {
  auto ob = [](const char* text) { return [text] { parse_ohnbar(text, "o.txt"); }; };
  expect_error(ob("0 1 1 1 5 5\n"), "o.txt", 1, "expected 7 columns");
  expect_error(ob("0 1 1 1 5 5 1\n0 1 1 1 5 q 1\n"), "o.txt", 2, "h");
  expect_error(ob("-10 1 1 1 5 5 1\n"), "o.txt", 1, "non-negative frame");
  expect_error(ob("0 1 NaN 1 5 5 1\n"), "o.txt", 1, "finite");
  expect_error(ob("0 1 1 1 5 5 0\n"), "o.txt", 1, "rank in 1..3");
  expect_error(ob("0 1 1 1 5 5 4\n"), "o.txt", 1, "rank in 1..3");
}

TEST(MedianRank, LowerMedianForEvenCounts) {
  EXPECT_EQ(median_rank({3}), 3);
  EXPECT_EQ(median_rank({3, 1, 2}), 2);
  EXPECT_EQ(median_rank({2, 1}), 1);           // lower of 1, 2
  EXPECT_EQ(median_rank({1, 2, 2, 1}), 1);     // sorted 1 1 2 2 -> r[1]
  EXPECT_EQ(median_rank({3, 3, 1, 1, 2, 3}), 2);  // 1 1 2 3 3 3 -> r[2]
  EXPECT_THROW(median_rank({}), Error);
}

// A hand-made Ohn-Bar root: three subjects, a suffixed file name, an old/ folder that must be
// ignored, a subject that did not rank the drive, a subject that ranked an object twice.
TEST(ReadOhnBarDrive, CombinesSubjectsByMedianVote) {
  test::TempDir dir;
  test::write_bytes(dir / "S1/2011_09_26_drive_0005_sync12345.txt",
        "0 1 10 20 30 40 1\n0 2 100 20 30 40 3\n10 1 12 20 30 40 1\n");
  test::write_bytes(dir / "S1/old/2011_09_26_drive_0005_sync.txt", "0 1 10 20 30 40 3\n0 9 1 1 1 1 3\n");
  test::write_bytes(dir / "S2/2011_09_26_drive_0005_sync.txt",
        "0 1 10 20 30 40 2\n0 2 100 20 30 40 1\n0 2 100 20 30 40 2\n");  // last line wins: 2
  test::write_bytes(dir / "S10/2011_09_26_drive_0005_sync7.txt", "0 1 10 20 30 40 3\n0 2 100 20 30 40 1\n");
  test::write_bytes(dir / "S3/2011_09_26_drive_0014_sync.txt", "0 1 1 1 1 1 1\n");  // other drive only
  test::write_bytes(dir / "S4/notes.txt", "not an annotation\n");

  std::map<std::pair<int, int>, std::vector<int>> votes;
  auto rows = read_ohnbar_drive(dir.str(), "0005", 1, &votes, OhnBarMerge::kAnnotated);
  ASSERT_EQ(rows.size(), 3u);  // (0,1) (0,2) (10,1); the old/ object 9 is ignored
  EXPECT_EQ(rows[0].frame, 0);
  EXPECT_EQ(rows[0].obj_id, 1);
  EXPECT_FLOAT_EQ(rows[0].box.x1, 10);
  EXPECT_FLOAT_EQ(rows[0].box.y1, 20);
  EXPECT_FLOAT_EQ(rows[0].box.x2, 40);  // x + w
  EXPECT_FLOAT_EQ(rows[0].box.y2, 60);  // y + h
  // Subjects in numeric order S1, S2, S10.
  EXPECT_EQ(votes.at({0, 1}), (std::vector<int>{1, 2, 3}));
  EXPECT_EQ(rows[0].label, 0);  // median 2
  EXPECT_EQ(votes.at({0, 2}), (std::vector<int>{3, 2, 1}));
  EXPECT_EQ(rows[1].label, 0);  // median 2
  EXPECT_EQ(votes.at({10, 1}), (std::vector<int>{1}));
  EXPECT_EQ(rows[2].label, 1);
  EXPECT_EQ(votes.count({0, 9}), 0u);

  // important_rank 2: medians 2, 2, 1 are all important.
  auto lenient = read_ohnbar_drive(dir.str(), "0005", 2, nullptr, OhnBarMerge::kAnnotated);
  for (const auto& r : lenient) EXPECT_EQ(r.label, 1);

  EXPECT_EQ(list_ohnbar_drives(dir.str()), (std::vector<std::string>{"0005", "0014"}));
  expect_error([&] { read_ohnbar_drive(dir.str(), "0099", 1); }, dir.str(), 0, "found none");
}

// pchip merge by hand. Track 1: S1 ranks 1 at frame 0 and 3 at frame 10 (a line, 1 + f / 5);
// S2 ranks it once, 1 at frame 10 (constant 1 along the track); S3 never ranks it (no vote).
// Track 2: S3 alone, rank 2 at frame 20 only. Extents: track 1 = 0..10, track 2 = 20..20.
//   S1 per frame: f 0..2 -> 1 (1.4 at f 2), f 3..7 -> 2 (1.6 .. 2.4), f 8..10 -> 3 (2.6 ..).
//   Merged with S2's 1: {1,1} -> 1 (f 0..2); {2,1} -> ceil(1.5) = 2 (f 3..7); {3,1} -> 2.
TEST(ReadOhnBarDrive, PchipSpreadsEachSubjectAlongTheTrack) {
  test::TempDir dir;
  test::write_bytes(dir / "S1/2011_09_26_drive_0005_sync.txt", "0 1 10 20 30 40 1\n10 1 20 20 40 40 3\n");
  test::write_bytes(dir / "S2/2011_09_26_drive_0005_sync.txt", "10 1 99 99 9 9 1\n");
  test::write_bytes(dir / "S3/2011_09_26_drive_0005_sync.txt", "20 2 5 6 7 8 2\n");
  std::map<std::pair<int, int>, std::vector<int>> votes;
  auto rows = read_ohnbar_drive(dir.str(), "0005", 1, &votes, OhnBarMerge::kPchip);
  ASSERT_EQ(rows.size(), 12u);  // 11 frames of track 1, 1 of track 2
  for (int f = 0; f <= 10; ++f) {
    EXPECT_EQ(rows[f].frame, f);
    EXPECT_EQ(rows[f].obj_id, 1);
    EXPECT_EQ(rows[f].label, f <= 2 ? 1 : 0) << f;  // merged 1 only on frames 0..2
  }
  EXPECT_EQ(votes.at({0, 1}), (std::vector<int>{1, 1}));  // S1, S2 in subject order
  EXPECT_EQ(votes.at({2, 1}), (std::vector<int>{1, 1}));
  EXPECT_EQ(votes.at({3, 1}), (std::vector<int>{2, 1}));
  EXPECT_EQ(votes.at({8, 1}), (std::vector<int>{3, 1}));
  EXPECT_EQ(votes.at({10, 1}), (std::vector<int>{3, 1}));
  EXPECT_EQ(rows[11].frame, 20);
  EXPECT_EQ(rows[11].obj_id, 2);
  EXPECT_EQ(votes.at({20, 2}), (std::vector<int>{2}));
  EXPECT_EQ(rows[11].label, 0);
  EXPECT_EQ(votes.size(), 12u);
  // Boxes: S1's at frames 0 and 10 (S2's box at 10 loses: S1 comes first); between them
  // (x, y, w, h) linear: frame 5 -> x 15, y 20, w 35, h 40 -> x1 15, y1 20, x2 50, y2 60.
  EXPECT_FLOAT_EQ(rows[10].box.x1, 20);
  EXPECT_FLOAT_EQ(rows[10].box.x2, 60);
  EXPECT_FLOAT_EQ(rows[5].box.x1, 15);
  EXPECT_FLOAT_EQ(rows[5].box.y1, 20);
  EXPECT_FLOAT_EQ(rows[5].box.x2, 50);
  EXPECT_FLOAT_EQ(rows[5].box.y2, 60);
  EXPECT_FLOAT_EQ(rows[11].box.x2, 12);

  // important_rank 2: merged 1 or 2 on every frame of track 1; track 2's 2 too.
  for (const auto& r : read_ohnbar_drive(dir.str(), "0005", 2, nullptr, OhnBarMerge::kPchip))
    EXPECT_EQ(r.label, 1) << r.frame << " " << r.obj_id;
  // The same files under the annotated rule: only frames 0, 10, 20.
  EXPECT_EQ(read_ohnbar_drive(dir.str(), "0005", 1, nullptr, OhnBarMerge::kAnnotated).size(), 3u);
}

TEST(ReadOhnBarDrive, RefusesAmbiguousAndMissingInput) {
  test::TempDir dir;
  expect_error([&] { read_ohnbar_drive(dir / "nope", "0005", 1); }, dir / "nope", 0, "S1..S18");
  expect_error([&] { read_ohnbar_drive(dir.str(), "0005", 1); }, dir.str(), 0, "subject folders");
  test::write_bytes(dir / "S1/2011_09_26_drive_0005_sync1.txt", "0 1 1 1 1 1 1\n");
  test::write_bytes(dir / "S1/2011_09_26_drive_0005_sync2.txt", "0 1 1 1 1 1 1\n");
  EXPECT_THROW(read_ohnbar_drive(dir.str(), "0005", 1), Error);
  test::write_bytes(dir / "S2/2011_09_26_drive_0014_sync.txt", "0 1 1 1 1 1 1\n0 2 1 1 1 1 7\n");
  expect_error([&] { read_ohnbar_drive(dir.str(), "0014", 1); },
               dir / "S2/2011_09_26_drive_0014_sync.txt", 2, "rank in 1..3");
}

// ---- OXTS -----------------------------------------------------------------------------
std::string oxts_row(double wu, int count = 30) {
  std::string s;
  for (int i = 0; i < count; ++i) {
    s += (i == OxtsRecord::kYawRateIndex ? std::to_string(wu) : std::to_string(i * 0.5));
    s += i + 1 < count ? " " : "\n";
  }
  return s;
}

TEST(ParseOxts, ReadsThirtyValuesAndYawRateInDegrees) {
  auto rec = parse_oxts(oxts_row(0.1), "o.txt");
  EXPECT_DOUBLE_EQ(rec.values[0], 0.0);
  EXPECT_DOUBLE_EQ(rec.values[29], 14.5);
  EXPECT_DOUBLE_EQ(rec.forward_speed(), 4.0);
  EXPECT_DOUBLE_EQ(rec.yaw_rate_rad_s(), 0.1);
  EXPECT_NEAR(rec.yaw_rate_deg_s(), 5.729578, 1e-6);
}

TEST(ParseOxts, RefusesMalformedRecords) {
  expect_error([] { parse_oxts("", "o.txt"); }, "o.txt", 0, "exactly one line");
  expect_error([] { parse_oxts(oxts_row(0, 29), "o.txt"); }, "o.txt", 1, "expected 30 columns");
  expect_error([] { parse_oxts(oxts_row(0, 31), "o.txt"); }, "o.txt", 1, "expected 30 columns");
  expect_error([] { parse_oxts(oxts_row(0) + oxts_row(0), "o.txt"); }, "o.txt", 2, "exactly one line");
  std::string nan_line = oxts_row(0);
  nan_line.replace(0, nan_line.find(' '), "nan");
  expect_error([&] { parse_oxts(nan_line, "o.txt"); }, "o.txt", 1, "OXTS value 0");
  std::string junk = oxts_row(0);
  junk.replace(0, junk.find(' '), "1.0x");
  expect_error([&] { parse_oxts(junk, "o.txt"); }, "o.txt", 1, "OXTS value 0");
}

TEST(ReadOxtsFolder, ReadsInOrderAndRefusesGapsAndMissingFolders) {
  test::TempDir dir;
  test::write_bytes(dir / "d/oxts/data/0000000000.txt", oxts_row(0.0));
  test::write_bytes(dir / "d/oxts/data/0000000001.txt", oxts_row(0.2));
  test::write_bytes(dir / "d/oxts/data/0000000002.txt", oxts_row(-0.3));
  auto recs = read_oxts_folder(dir / "d");
  ASSERT_EQ(recs.size(), 3u);
  EXPECT_DOUBLE_EQ(recs[1].yaw_rate_rad_s(), 0.2);
  EXPECT_DOUBLE_EQ(recs[2].yaw_rate_rad_s(), -0.3);

  std::filesystem::remove(dir / "d/oxts/data/0000000001.txt");
  expect_error([&] { read_oxts_folder(dir / "d"); }, dir / "d/oxts/data/0000000001.txt", 0, "missing");
  expect_error([&] { read_oxts_folder(dir / "none"); }, dir / "none/oxts/data", 0, "OXTS folder");
}

TEST(ParseTimestamps, SecondsSinceTheFirstAcrossMidnight) {
  auto t = parse_timestamps(
      "2011-09-26 13:02:25.964389445\n2011-09-26 13:02:26.074347616\n"
      "2011-09-26 23:59:59.500000000\n2011-09-27 00:00:00.250000000\n",
      "ts.txt");
  ASSERT_EQ(t.size(), 4u);
  EXPECT_DOUBLE_EQ(t[0], 0.0);
  EXPECT_NEAR(t[1], 0.109958171, 1e-6);
  EXPECT_NEAR(t[3] - t[2], 0.75, 1e-6);
}

TEST(ParseTimestamps, RefusesMalformedLines) {
  auto ts = [](const char* text) { return [text] { parse_timestamps(text, "ts.txt"); }; };
  expect_error(ts(""), "ts.txt", 0, "empty");
  expect_error(ts("2011-09-26 13:02:25.9\n2011-09-26\n"), "ts.txt", 2, "YYYY-MM-DD");
  expect_error(ts("2011-09-26 13:02:2x.9\n"), "ts.txt", 1, "YYYY-MM-DD");
  expect_error(ts("2011-13-26 13:02:25.9\n"), "ts.txt", 1, "valid date");
  expect_error(ts("2011-09-26 25:02:25.9\n"), "ts.txt", 1, "valid date");
}

// ---- KITTI tracking -------------------------------------------------------------------
constexpr const char* kDontCare =
    "0 -1 DontCare -1 -1 -10.000000 219.31 188.49 245.50 218.56 -1000 -1000 -1000 -10 -1 -1 -1\n";
constexpr const char* kVan =
    "0 0 Van 0 0 -1.793451 296.744956 161.752147 455.226042 292.372804 2.000000 1.823255 "
    "4.433886 -4.552284 1.858523 13.410495 -2.115488\n";

TEST(ParseKittiTracking, ReadsRowsAndDropsDontCare) {
  auto rows = parse_kitti_tracking(std::string(kDontCare) + kVan + kDontCare, "l.txt");
  ASSERT_EQ(rows.size(), 1u);
  const auto& r = rows[0];
  EXPECT_EQ(r.frame, 0);
  EXPECT_EQ(r.track_id, 0);
  EXPECT_EQ(r.type, "Van");
  EXPECT_NEAR(r.alpha, -1.793451, 1e-9);
  EXPECT_NEAR(r.box.x1, 296.744956, 1e-3);
  EXPECT_NEAR(r.box.y2, 292.372804, 1e-3);
  EXPECT_NEAR(r.dimensions[2], 4.433886, 1e-9);
  EXPECT_NEAR(r.location[2], 13.410495, 1e-9);
  EXPECT_NEAR(r.rotation_y, -2.115488, 1e-9);
  EXPECT_TRUE(parse_kitti_tracking("", "l.txt").empty());
}

TEST(ParseKittiTracking, RefusesMalformedLines) {
  auto replace_field = [](std::string line, int index, const std::string& value) {
    auto f = split_fields(line);
    std::string out;
    for (int i = 0; i < static_cast<int>(f.size()); ++i)
      out += (i == index ? value : std::string(f[i])) + (i + 1 < static_cast<int>(f.size()) ? " " : "\n");
    return out;
  };
  auto tr = [](std::string text) { return [text] { parse_kitti_tracking(text, "l.txt"); }; };
  std::string van = kVan;
  expect_error(tr(std::string(kVan) + "0 0 Van 0 0 1 2 3\n"), "l.txt", 2, "expected 17 columns");
  expect_error(tr(replace_field(van, 0, "-1")), "l.txt", 1, "non-negative frame");
  expect_error(tr(replace_field(van, 2, "Bus")), "l.txt", 1, "object type");
  expect_error(tr(replace_field(van, 6, "nan")), "l.txt", 1, "finite");
  expect_error(tr(replace_field(van, 10, "tall")), "l.txt", 1, "height");
  expect_error(tr(replace_field(van, 3, "3")), "l.txt", 1, "truncated in 0..2");
  expect_error(tr(replace_field(van, 4, "4")), "l.txt", 1, "occluded in 0..3");
  expect_error(tr(replace_field(van, 1, "-1")), "l.txt", 1, "track_id");
  // A DontCare row must still be well formed.
  expect_error(tr(replace_field(kDontCare, 7, "oops")), "l.txt", 1, "top");
}

// ---- CULane ---------------------------------------------------------------------------
TEST(ParseCulaneLines, ReadsLanes) {
  auto lanes = parse_culane_lines("10 590 20.5 570 30 550\n\n700 590 690 570\n", "l.lines.txt");
  ASSERT_EQ(lanes.size(), 2u);
  ASSERT_EQ(lanes[0].points.size(), 3u);
  EXPECT_FLOAT_EQ(lanes[0].points[1].first, 20.5f);
  EXPECT_FLOAT_EQ(lanes[0].points[1].second, 570.f);
  ASSERT_EQ(lanes[1].points.size(), 2u);
  EXPECT_FLOAT_EQ(lanes[1].points[1].first, 690.f);
  EXPECT_TRUE(parse_culane_lines("", "l.lines.txt").empty());  // a frame without lanes
}

TEST(ParseCulaneLines, RefusesMalformedLanes) {
  auto cl = [](const char* text) { return [text] { parse_culane_lines(text, "l.lines.txt"); }; };
  expect_error(cl("10 590 20 570\n5 5\n"), "l.lines.txt", 2, "at least 2 points");
  expect_error(cl("10 590 20\n"), "l.lines.txt", 1, "odd number");
  expect_error(cl("10 590 20 abc\n"), "l.lines.txt", 1, "y");
  expect_error(cl("10 590 inf 570\n"), "l.lines.txt", 1, "finite");
}

// ---- MOTChallenge --------------------------------------------------------------------
TEST(ParseMot, ConvertsFramesAndBoxesAndDropsIgnoredRows) {
  // gt.txt (9 columns: flag 0 = ignore), tracker output (10 columns), spaces around commas.
  auto rows = parse_mot("1,3,10.5,20,30,40,1,1,0.8\n1,4,0,0,5,5,0,7,1\n2, 3, 11, 21, 30, 40, 0.9, -1, -1, -1\n",
                        "m.txt");
  ASSERT_EQ(rows.size(), 2u);
  EXPECT_EQ(rows[0].frame, 0);
  EXPECT_EQ(rows[0].track_id, 3);
  EXPECT_FLOAT_EQ(rows[0].box.x1, 10.5f);
  EXPECT_FLOAT_EQ(rows[0].box.y1, 20.f);
  EXPECT_FLOAT_EQ(rows[0].box.x2, 40.5f);
  EXPECT_FLOAT_EQ(rows[0].box.y2, 60.f);
  EXPECT_EQ(rows[1].frame, 1);
  EXPECT_DOUBLE_EQ(rows[1].conf, 0.9);
  EXPECT_EQ(parse_mot("3,1,1,2,3,4\n", "m.txt").at(0).conf, 1.0);  // 6 columns: conf 1
  EXPECT_TRUE(parse_mot("", "m.txt").empty());
}

TEST(ParseMot, RefusesMalformedLines) {
  expect_error([] { parse_mot("1,1,2,3,4\n", "m.txt"); }, "m.txt", 1, "expected 6 to 10 columns");
  expect_error([] { parse_mot("1,1,2,3,4,5\n0,1,2,3,4,5\n", "m.txt"); }, "m.txt", 2, "MOT frames start at 1");
  expect_error([] { parse_mot("1,-1,2,3,4,5,0.9\n", "m.txt"); }, "m.txt", 1, "untracked detection");
  expect_error([] { parse_mot("1,1,2,3,-4,5\n", "m.txt"); }, "m.txt", 1, "bb_width and bb_height >= 0");
  expect_error([] { parse_mot("1,1,2,,4,5\n", "m.txt"); }, "m.txt", 1, "empty column 4");
  expect_error([] { parse_mot("1,1,2,x,4,5\n", "m.txt"); }, "m.txt", 1, "bb_top");
  expect_error([] { parse_mot("1,1,3e38,0,3e38,5\n", "m.txt"); }, "m.txt", 1, "beyond float range");
}

// ---- KITTI calibration, yaw CSV -------------------------------------------------------
TEST(ParseKittiCalibration, ReadsPRect02) {
  const std::string text =
      "calib_time: 09-Jan-2012 13:57:47\nP_rect_00: 7 0 6 0 0 7 1 0 0 0 1 0\n"
      "P_rect_02: 7.215377e+02 0 6.095593e+02 4.48e+01 0 7.2e+02 1.728540e+02 0.2 0 0 1 0.003\n";
  const CameraIntrinsics k = parse_kitti_calibration(text, "c.txt");
  EXPECT_DOUBLE_EQ(k.fx, 721.5377);
  EXPECT_DOUBLE_EQ(k.fy, 720.0);
  EXPECT_DOUBLE_EQ(k.cx, 609.5593);
  EXPECT_DOUBLE_EQ(k.cy, 172.854);
  EXPECT_DOUBLE_EQ(parse_kitti_calibration(text, "c.txt", "00").fx, 7.0);
  expect_error([] { parse_kitti_calibration("S_rect_02: 1 2\n", "c.txt"); }, "c.txt", 0, "no P_rect_02: line");
  expect_error([] { parse_kitti_calibration("P_rect_02: 1 2 3\n", "c.txt"); }, "c.txt", 1, "12 numbers");
  expect_error([] { parse_kitti_calibration("P_rect_02: 0 0 1 0 0 0 1 0 0 0 1 0\n", "c.txt"); }, "c.txt", 1,
               "positive focal lengths");
}

TEST(ParseYawCsv, ReadsFramesInOrder) {
  EXPECT_EQ(parse_yaw_csv("frame,yaw_rate_deg_s\n0,1.5\n1,-2\n", "y.csv"), (std::vector<double>{1.5, -2}));
  EXPECT_EQ(parse_yaw_csv("0 3\n1 4\n", "y.csv"), (std::vector<double>{3, 4}));
  expect_error([] { parse_yaw_csv("0,1\n2,1\n", "y.csv"); }, "y.csv", 2, "expected frame 1");
  expect_error([] { parse_yaw_csv("0,1,2\n", "y.csv"); }, "y.csv", 1, "expected 2 columns");
  expect_error([] { parse_yaw_csv("frame,yaw\n", "y.csv"); }, "y.csv", 0, "no yaw rates");
}

TEST(ParseRuleLabels, RoundTripsAndRefusesBadRows) {
  const std::vector<RuleLabel> rows{{0, 3, 1, "traffic_rule", false, 1, 1, 1},
                                    {0, 7, 0, "none", true, 0, 0, 0},
                                    {2, 1, 0, "intention", false, 1, 0, 0}};
  const std::string text = format_rule_labels(rows);
  EXPECT_EQ(text.rfind("# frame obj_id label rule", 0), 0u) << text;
  const auto back = parse_rule_labels(text, "r.txt");
  ASSERT_EQ(back.size(), 3u);
  EXPECT_EQ(back[1].rule, "none");
  EXPECT_TRUE(back[1].noise_flipped);
  EXPECT_EQ(back[2].straight, 1);
  EXPECT_EQ(format_rule_labels(back), text);
  auto parse = [](const char* t) { return [t] { parse_rule_labels(t, "r.txt"); }; };
  expect_error(parse("0 3 1 traffic_rule 0 1 1\n"), "r.txt", 1, "expected 8 columns");
  expect_error(parse("0 3 2 traffic_rule 0 1 1 1\n"), "r.txt", 1, "label 0 or 1");
  expect_error(parse("0 3 1 solid_line 0 1 1 1\n"), "r.txt", 1, "unknown rule 'solid_line'");
  expect_error(parse("0 3 1 none 0 1 1 1\n0 3 1 none 0 1 1 1\n"), "r.txt", 2, "sorted by (frame, obj_id)");
  expect_error(parse("-1 3 1 none 0 1 1 1\n"), "r.txt", 1, "non-negative frame");
  expect_error(parse("0 3 1 none 0 1 7 1\n"), "r.txt", 1, "no_solid 0 or 1");
}

TEST(CounterfactualLabel, ChangesOnlyTheWorldsOwnCasesAndKeepsNoiseElsewhere) {
  //                         frame obj label rule           flipped straight no_solid sidewalk
  const RuleLabel crossing{0, 1, 1, "intention", false, 0, 1, 1};        // turned towards: straight -> 0
  const RuleLabel walker{0, 2, 1, "semantic_context", false, 1, 1, 0};   // on the road: sidewalk -> 0
  const RuleLabel oncoming{0, 3, 1, "traffic_rule", false, 1, 1, 1};     // no solid line: solid -> 0
  const RuleLabel noisy{0, 4, 1, "bottom_up", true, 0, 0, 0};            // rules say 0, noise made it 1
  for (auto world : {Counterfactual::kStraight, Counterfactual::kSidewalk, Counterfactual::kSolidLine})
    EXPECT_EQ(counterfactual_label(noisy, world), 1) << "the label's noise is kept where no world changes it";
  EXPECT_EQ(counterfactual_label(crossing, Counterfactual::kStraight), 0);
  EXPECT_EQ(counterfactual_label(crossing, Counterfactual::kSidewalk), 1);
  EXPECT_EQ(counterfactual_label(crossing, Counterfactual::kSolidLine), 1);
  EXPECT_EQ(counterfactual_label(walker, Counterfactual::kSidewalk), 0);
  EXPECT_EQ(counterfactual_label(walker, Counterfactual::kStraight), 1);
  EXPECT_EQ(counterfactual_label(oncoming, Counterfactual::kSolidLine), 0);
  EXPECT_EQ(counterfactual_label(oncoming, Counterfactual::kStraight), 1);
  // A noise-flipped case of the rule: the world's noise-free decision wins where it differs.
  const RuleLabel flipped_walker{0, 5, 0, "semantic_context", true, 1, 1, 0};
  EXPECT_EQ(counterfactual_label(flipped_walker, Counterfactual::kSidewalk), 0);
  EXPECT_EQ(rules_dir_beside("/d/annotations/toi/"), "/d/annotations/rules");
  EXPECT_EQ(rules_dir_beside("/d/annotations/toi"), "/d/annotations/rules");
}

TEST(ReadFile, MissingFileNamesIt) {
  expect_error([] { read_file("/nonexistent/toi/0001.txt"); }, "/nonexistent/toi/0001.txt", 0, "cannot open");
}

}  // namespace
}  // namespace toi::data
