// Parsers on the real files of ../shared/data. Expected figures were counted independently
// with awk over the same files (noted beside each), not produced by this code.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <sstream>

#include "core/text.h"
#include "data/parsers.h"
#include "test_util.h"

namespace toi::data {
namespace {

using test::shared;

TEST(RealDataToi, ParsesEveryFileWithThePaperFigures) {
  TOI_REQUIRE_SHARED_DATA();
  const std::string dir = shared("toi/annotation");
  size_t files = 0, objects = 0, important = 0, degenerate = 0;
  for (const auto& entry : std::filesystem::directory_iterator(dir)) {
    if (entry.path().extension() != ".txt") continue;
    ++files;
    for (const auto& r : parse_toi(read_file(entry.path().string()), entry.path().string())) {
      ++objects;
      important += r.label;
      degenerate += r.box.degenerate();
    }
  }
  EXPECT_EQ(files, 14u);
  EXPECT_EQ(objects, 14843u);   // cat *.txt | wc -l
  EXPECT_EQ(important, 1746u);  // awk '$7==1'
  EXPECT_EQ(degenerate, 444u);  // awk '$5<=$3 || $6<=$4'

  const std::string f = dir + "/0009.txt";
  auto rows = parse_toi(read_file(f), f);
  std::set<int> frames, tracks;
  size_t imp = 0;
  for (const auto& r : rows) {
    frames.insert(r.frame);
    tracks.insert(r.obj_id);
    imp += r.label;
  }
  EXPECT_EQ(rows.size(), 2893u);
  EXPECT_EQ(imp, 238u);
  EXPECT_EQ(frames.size(), 426u);
  EXPECT_EQ(tracks.size(), 98u);
  // First line of 0009.txt: "0 1 776 166 1240 373 0".
  EXPECT_EQ(rows[0].frame, 0);
  EXPECT_EQ(rows[0].obj_id, 1);
  EXPECT_FLOAT_EQ(rows[0].box.x2, 1240);
}

TEST(RealDataOxts, ReadsAll108FilesOfDrive0001) {
  TOI_REQUIRE_SHARED_DATA();
  const std::string drive = shared("kitti/raw/2011_09_26/2011_09_26_drive_0001_sync");
  auto recs = read_oxts_folder(drive);
  ASSERT_EQ(recs.size(), 108u);
  double peak = 0;
  size_t peak_frame = 0;
  for (size_t i = 0; i < recs.size(); ++i) {
    if (std::fabs(recs[i].yaw_rate_deg_s()) > peak) {
      peak = std::fabs(recs[i].yaw_rate_deg_s());
      peak_frame = i;
    }
  }
  EXPECT_NEAR(peak, 2.34, 0.01);
  EXPECT_EQ(peak_frame, 11u);  // awk: |$23| peaks at 0.0409251 in 0000000011.txt
  EXPECT_NEAR(recs[0].values[0], 49.015003823272, 1e-9);  // latitude of frame 0

  const std::string ts = drive + "/oxts/timestamps.txt";
  auto t = parse_timestamps(read_file(ts), ts);
  ASSERT_EQ(t.size(), 108u);
  EXPECT_DOUBLE_EQ(t[0], 0.0);
  EXPECT_NEAR(t.back(), 37.004854985 - 25.964389445, 1e-6);  // 13:02:37.00 - 13:02:25.96
  for (size_t i = 1; i < t.size(); ++i) EXPECT_GT(t[i], t[i - 1]);
}

TEST(RealDataTracking, ReadsTheThreeLabelFilesAndDropsDontCare) {
  TOI_REQUIRE_SHARED_DATA();
  // wc -l and awk '$3!="DontCare"' over label_02/000{0,1,2}.txt.
  const std::map<std::string, std::pair<size_t, size_t>> expected = {
      {"0000", {1089, 711}}, {"0001", {4271, 3030}}, {"0002", {2098, 1497}}};
  for (const auto& [seq, counts] : expected) {
    const std::string path = shared("kitti/tracking/label_02/" + seq + ".txt");
    const std::string text = read_file(path);
    EXPECT_EQ(split_lines(text).size(), counts.first) << seq;
    auto rows = parse_kitti_tracking(text, path);
    EXPECT_EQ(rows.size(), counts.second) << seq;
    for (const auto& r : rows) {
      ASSERT_NE(r.type, "DontCare");
      EXPECT_GE(r.track_id, 0);
    }
  }
  // 0000.txt line 3: "0 0 Van 0 0 -1.793451 296.744956 161.752147 455.226042 292.372804 ...".
  const std::string path = shared("kitti/tracking/label_02/0000.txt");
  auto rows = parse_kitti_tracking(read_file(path), path);
  EXPECT_EQ(rows[0].type, "Van");
  EXPECT_NEAR(rows[0].box.x2, 455.226042, 1e-3);
}

// The Ohn-Bar ranks of one drive, read here independently of the library: per subject folder
// (top level only), the file for the drive; a subject's last line for an object counts.
std::map<std::pair<int, int>, std::vector<int>> independent_votes(const std::string& root,
                                                                  const std::string& drive) {
  std::map<std::pair<int, int>, std::vector<int>> votes;
  for (int s = 1; s <= 18; ++s) {
    const std::string dir = root + "/S" + std::to_string(s);
    std::map<std::pair<int, int>, int> last;
    for (const auto& entry : std::filesystem::directory_iterator(dir)) {
      const std::string name = entry.path().filename().string();
      if (!entry.is_regular_file() || name.rfind("2011_09_26_drive_" + drive + "_sync", 0) != 0) continue;
      std::ifstream in(entry.path());
      int frame, obj, rank;
      double x, y, w, h;
      while (in >> frame >> obj >> x >> y >> w >> h >> rank) last[{frame, obj}] = rank;
    }
    for (const auto& [key, rank] : last) votes[key].push_back(rank);
  }
  return votes;
}

TEST(RealDataOhnBar, CombinesThe18SubjectsByMedianVote) {
  TOI_REQUIRE_SHARED_DATA();
  const std::string root = shared("ohnbar/annontations");
  EXPECT_EQ(list_ohnbar_drives(root),
            (std::vector<std::string>{"0005", "0014", "0032", "0036", "0051", "0059", "0084", "0091"}));

  std::map<std::pair<int, int>, std::vector<int>> votes;
  auto rows = read_ohnbar_drive(root, "0084", 1, &votes, OhnBarMerge::kAnnotated);
  auto expected = independent_votes(root, "0084");
  ASSERT_EQ(rows.size(), expected.size());
  EXPECT_EQ(rows.size(), 291u);  // awk: unique (frame, obj_id) over S*/..._0084_sync*.txt
  size_t important = 0;
  for (const auto& r : rows) {
    auto ranks = expected.at({r.frame, r.obj_id});
    auto got = votes.at({r.frame, r.obj_id});
    std::sort(ranks.begin(), ranks.end());
    std::sort(got.begin(), got.end());
    ASSERT_EQ(got, ranks) << r.frame << " " << r.obj_id;
    int lower_median = ranks[(ranks.size() - 1) / 2];
    EXPECT_EQ(r.label, lower_median <= 1 ? 1 : 0) << r.frame << " " << r.obj_id;
    important += r.label;
  }
  EXPECT_GT(important, 0u);

  // Looked up by hand (grep '^370 14 ' S*/2011_09_26_drive_0084_sync*.txt): ranks
  // S1..S18 = 2 1 1 2 1 1 1 2 1 2 1 2 2 2 2 2 1 1 -> nine 1s, nine 2s: lower median 1.
  auto it = std::find_if(rows.begin(), rows.end(),
                         [](const AnnotationRow& r) { return r.frame == 370 && r.obj_id == 14; });
  ASSERT_NE(it, rows.end());
  EXPECT_EQ(votes.at({370, 14}), (std::vector<int>{2, 1, 1, 2, 1, 1, 1, 2, 1, 2, 1, 2, 2, 2, 2, 2, 1, 1}));
  EXPECT_EQ(it->label, 1);
  EXPECT_NEAR(it->box.x1, 498.3216, 1e-3);
  EXPECT_NEAR(it->box.x2, 498.3216 + 151.6025, 1e-3);
  EXPECT_NEAR(it->box.y2, 179.2591 + 144.4575, 1e-3);
  // 180 17: ranked by 13 subjects (S2..S6 did not): S1 2, S7 1, S8 2, S9 3, S10 3, S11 2,
  // S12..S17 3, S18 2 -> sorted 1 2 2 2 2 3 3 3 3 3 3 3 3, median 3: not important.
  EXPECT_EQ(votes.at({180, 17}), (std::vector<int>{2, 1, 2, 3, 3, 2, 3, 3, 3, 3, 3, 3, 2}));
  auto it2 = std::find_if(rows.begin(), rows.end(),
                          [](const AnnotationRow& r) { return r.frame == 180 && r.obj_id == 17; });
  ASSERT_NE(it2, rows.end());
  EXPECT_EQ(it2->label, 0);

  // S15 ranked (130, 68) of drive 0091 twice (lines 76: rank 1, 79: rank 3): its vote is its
  // last answer, 3. Ranked by S1 and S7..S18 (grep by hand): 3 3 1 3 3 1 3 3 3 3 3 3 3.
  std::map<std::pair<int, int>, std::vector<int>> votes91;
  read_ohnbar_drive(root, "0091", 1, &votes91, OhnBarMerge::kAnnotated);
  EXPECT_EQ(votes91.at({130, 68}), (std::vector<int>{3, 3, 1, 3, 3, 1, 3, 3, 3, 3, 3, 3, 3}));
}

// The 8 drives under both merges, rank <= 1 and <= 2. The pchip figures were counted by an
// independent Python script (Hermite basis form of pchip with the textbook Fritsch-Carlson
// slopes, MATLAB round, median ceil), matching the earlier analysis of these files:
// 3,113 frames, 13,868 (frame, obj_id) rows, 558 important at rank <= 1 (4.0 %), 2,974 at
// rank <= 2 (21.4 %). The annotated figures are the awk counts of RealDataStats.
TEST(RealDataOhnBar, DenseCountsOfBothMerges) {
  TOI_REQUIRE_SHARED_DATA();
  const std::string root = shared("ohnbar/annontations");
  struct Counts {
    size_t frames = 0, rows = 0, important1 = 0, important2 = 0;
    std::map<int, size_t> votes;  // rank -> how many subject votes gave it, over all rows
  };
  auto count = [&](OhnBarMerge merge) {
    Counts c;
    for (const auto& id : list_ohnbar_drives(root)) {
      std::map<std::pair<int, int>, std::vector<int>> votes;
      auto rank1 = read_ohnbar_drive(root, id, 1, &votes, merge);
      auto rank2 = read_ohnbar_drive(root, id, 2, nullptr, merge);
      EXPECT_EQ(rank1.size(), rank2.size()) << id;
      for (const auto& [key, ranks] : votes)
        for (int r : ranks) ++c.votes[r];
      std::set<int> frames;
      for (const auto& r : rank1) {
        frames.insert(r.frame);
        c.important1 += r.label;
      }
      for (const auto& r : rank2) c.important2 += r.label;
      c.frames += frames.size();
      c.rows += rank1.size();
    }
    return c;
  };
  const Counts dense = count(OhnBarMerge::kPchip);
  EXPECT_EQ(dense.frames, 3113u);
  EXPECT_EQ(dense.rows, 13868u);
  EXPECT_EQ(dense.important1, 558u);
  EXPECT_EQ(dense.important2, 2974u);
  // The interpolated votes themselves (same script): 20,032 ones, 51,874 twos, 177,695 threes.
  // Sensitive to the extrapolation (78 votes differ if the end ranks were held instead) and to
  // rounding exact halves (6 votes are 1.5 exactly but 1.4999999999999998 as evaluated; taken
  // as 1 they would give 20,038 / 51,868 / 177,695, with the same merged labels).
  EXPECT_EQ(dense.votes, (std::map<int, size_t>{{1, 20032}, {2, 51874}, {3, 177695}}));
  const Counts sparse = count(OhnBarMerge::kAnnotated);
  EXPECT_EQ(sparse.frames, 321u);
  EXPECT_EQ(sparse.rows, 1738u);
  EXPECT_EQ(sparse.important1, 88u);
  EXPECT_EQ(sparse.important2, 395u);

  // Drive 0084 (Python, per drive): 381 frames, 2,406 rows, 0 at rank <= 1, 220 at rank <= 2.
  // Every annotated (frame, obj_id) is a dense row, and each track covers its frames without
  // gaps.
  std::map<std::pair<int, int>, std::vector<int>> votes;
  auto dense84 = read_ohnbar_drive(root, "0084", 2, &votes, OhnBarMerge::kPchip);
  EXPECT_EQ(dense84.size(), 2406u);
  size_t important = 0;
  std::map<int, std::set<int>> track_frames;
  for (const auto& r : dense84) {
    important += r.label;
    track_frames[r.obj_id].insert(r.frame);
  }
  EXPECT_EQ(important, 220u);
  for (const auto& [obj, frames] : track_frames)
    EXPECT_EQ(static_cast<int>(frames.size()), *frames.rbegin() - *frames.begin() + 1) << obj;
  for (const auto& [key, ranks] : independent_votes(root, "0084")) {
    ASSERT_EQ(votes.count(key), 1u) << key.first << " " << key.second;
    EXPECT_GE(votes.at(key).size(), ranks.size());  // subjects who skipped the frame vote too
  }
}

}  // namespace
}  // namespace toi::data
