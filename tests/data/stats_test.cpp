// Dataset statistics: hand-made drives, and the paper's figures on the real annotation files.
#include "data/stats.h"

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "data/dataset.h"
#include "test_util.h"

namespace toi::data {
namespace {

Drive drive(const std::string& id, std::vector<AnnotationRow> rows) {
  Drive d;
  d.id = id;
  d.rows = std::move(rows);
  return d;
}

TEST(ComputeStats, CountsFramesObjectsImportantDegenerateTracks) {
  std::vector<Drive> drives = {
      drive("0001", {{0, 1, {0, 0, 5, 5}, 1}, {0, 2, {3, 0, 3, 5}, 0}, {4, 1, {0, 0, 5, 5}, 1}}),
      drive("0002", {{7, 3, {0, 5, 5, 4}, 0}})};
  drives[1].raw_dir = "/raw/0002";
  drives[1].num_frames = 9;
  drives[1].image_width = 640;
  drives[1].image_height = 200;
  drives[1].yaw_rate_deg_s = {0.5, -3.25, 1.0};
  DatasetStats s = compute_stats(drives);
  EXPECT_EQ(s.total.drives, 2);
  EXPECT_EQ(s.total.frames, 3);  // 0, 4 of 0001; 7 of 0002
  EXPECT_EQ(s.total.objects, 4);
  EXPECT_EQ(s.total.important, 2);
  EXPECT_EQ(s.total.degenerate, 2);  // x2 == x1, and y2 < y1
  EXPECT_EQ(s.total.tracks, 3);
  EXPECT_EQ(s.per_drive.at("0001").frames, 2);
  EXPECT_EQ(s.per_drive.at("0001").tracks, 2);
  EXPECT_EQ(s.raw.count("0001"), 0u);
  EXPECT_EQ(s.raw.at("0002").num_frames, 9);
  EXPECT_DOUBLE_EQ(s.raw.at("0002").max_abs_yaw_rate_deg_s, 3.25);

  auto j = nlohmann::json::parse(stats_to_json(s));
  for (const char* key : {"drives", "frames", "objects", "important", "degenerate", "tracks"}) {
    ASSERT_TRUE(j.contains(key)) << key;
    ASSERT_TRUE(j["per_drive"]["0001"].contains(key)) << key;
  }
  EXPECT_EQ(j["objects"], 4);
  EXPECT_EQ(j["per_drive"]["0002"]["degenerate"], 1);
  EXPECT_EQ(j["per_drive"]["0002"]["image_width"], 640);
  EXPECT_DOUBLE_EQ(j["per_drive"]["0002"]["max_abs_yaw_rate_deg_s"].get<double>(), 3.25);
  EXPECT_FALSE(j["per_drive"]["0001"].contains("raw_frames"));

  const std::string table = stats_table(s);
  EXPECT_NE(table.find("important"), std::string::npos);
  EXPECT_NE(table.find("640x200"), std::string::npos);
  EXPECT_NE(table.find("2 drives (scenes), 3 annotated frames, 4 objects (50.0 % important)"),
            std::string::npos)
      << table;

  // No drives: valid, empty JSON.
  auto empty = nlohmann::json::parse(stats_to_json(compute_stats({})));
  EXPECT_EQ(empty["drives"], 0);
  EXPECT_TRUE(empty["per_drive"].empty());
}

TEST(RealDataStats, TOIAnnotationsMatchTheIssueFigures) {
  TOI_REQUIRE_SHARED_DATA();
  DataConfig c;
  auto drives = load_drives(test::shared_data_dir() + "/toi/annotation", "", c);
  DatasetStats s = compute_stats(drives);
  EXPECT_EQ(s.total.drives, 14);
  EXPECT_EQ(s.total.objects, 14843);
  EXPECT_EQ(s.total.important, 1746);
  EXPECT_EQ(s.total.degenerate, 444);
  EXPECT_EQ(s.total.frames, 3276);  // sum of distinct frames per file (awk)
  EXPECT_EQ(s.total.tracks, 395);   // sum of distinct obj_id per file (awk)
  const auto& d9 = s.per_drive.at("0009");
  EXPECT_EQ(d9.objects, 2893);
  EXPECT_EQ(d9.important, 238);
  EXPECT_EQ(d9.frames, 426);
  EXPECT_EQ(d9.tracks, 98);
  EXPECT_EQ(d9.degenerate, 148);
  auto j = nlohmann::json::parse(stats_to_json(s));
  EXPECT_EQ(j["objects"], 14843);
  EXPECT_EQ(j["per_drive"]["0009"]["tracks"], 98);
  EXPECT_EQ(j["per_drive"].size(), 14u);
}

TEST(RealDataStats, OhnBarCombinedObjects) {
  TOI_REQUIRE_SHARED_DATA();
  DataConfig c;
  c.format = "ohnbar";
  c.ohnbar_merge = "annotated";
  c.ohnbar_important_rank = 1;
  auto drives = load_drives(test::shared_data_dir() + "/ohnbar/annontations", "", c);
  DatasetStats s = compute_stats(drives);
  // Computed with awk over S*/ (top level), a subject's last line per object, lower median:
  // important when 2 * (number of rank-1 votes) >= number of votes.
  EXPECT_EQ(s.total.drives, 8);
  EXPECT_EQ(s.total.objects, 1738);
  EXPECT_EQ(s.total.important, 88);
  EXPECT_EQ(s.total.frames, 321);
  EXPECT_EQ(s.total.tracks, 398);
  EXPECT_EQ(s.total.degenerate, 0);
  EXPECT_EQ(s.per_drive.at("0005").objects, 74);
  EXPECT_EQ(s.per_drive.at("0005").important, 16);
  EXPECT_EQ(s.per_drive.at("0091").important, 23);
  EXPECT_EQ(s.per_drive.at("0084").important, 1);
}

}  // namespace
}  // namespace toi::data
