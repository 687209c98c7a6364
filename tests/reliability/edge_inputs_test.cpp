// Inputs at the edges of the data layer (docs/reliability.md, "Edge inputs"): a clip with 0
// objects, a frame with 200 objects, boxes outside the image, OXTS with fewer records than
// frames, an annotation naming frames beyond the drive. Built as a synthetic KITTI raw drive.
#include <gtest/gtest.h>

#include <cstdio>
#include <opencv2/imgcodecs.hpp>
#include <string>

#include "core/error.h"
#include "core/fs.h"
#include "data/dataset.h"
#include "test_util.h"

namespace toi {
namespace {

// A KITTI raw drive 0001 (`images` frames of 40x20 pixels, `oxts` OXTS records) under dir/raw
// and its TOI annotation file dir/ann/0001.txt holding `rows`.
void make_drive(const test::TempDir& dir, int images, int oxts, const std::string& rows) {
  const std::string drive = dir / "raw/2011_09_26/2011_09_26_drive_0001_sync";
  make_dirs(drive + "/image_02/data");
  make_dirs(drive + "/oxts/data");
  char name[64];
  for (int f = 0; f < images; ++f) {
    std::snprintf(name, sizeof name, "/image_02/data/%010d.png", f);
    ASSERT_TRUE(cv::imwrite(drive + name, cv::Mat(20, 40, CV_8UC3, cv::Scalar(0, 80, 160))));
  }
  for (int f = 0; f < oxts; ++f) {
    std::string line;
    for (int i = 0; i < 30; ++i) line += (i ? " " : "") + std::string(i == 22 ? "0.05" : "1");
    std::snprintf(name, sizeof name, "/oxts/data/%010d.txt", f);
    atomic_write(drive + name, line + "\n");
  }
  atomic_write(dir / "ann/0001.txt", rows);
}

data::DataConfig tiny_config(const std::string& degenerate = "clamp") {
  data::DataConfig c;
  c.clip_length = 3;
  c.degenerate = degenerate;
  return c;
}

std::vector<data::Drive> load(const test::TempDir& dir, const data::DataConfig& c) {
  return data::load_drives(dir / "ann", dir / "raw", c);
}

// Every box of a frame degenerate: under `skip` the clip has 0 objects (counted), under `clamp`
// each box grows to min_box_px.
TEST(EdgeInputs, ClipWithZeroObjectsUnderSkipCountsTheDroppedOnes) {
  test::TempDir dir;
  make_drive(dir, 4, 4, "0 1 10 5 20 15 0\n2 1 10 5 10 15 1\n2 2 30 8 29 7 0\n");
  auto drives = load(dir, tiny_config("skip"));
  ASSERT_EQ(drives.size(), 1u);
  data::Clip clip = data::build_clip(drives[0], 2, tiny_config("skip"));
  EXPECT_TRUE(clip.objects.empty());
  EXPECT_EQ(clip.skipped_degenerate, 2);
  EXPECT_EQ(clip.frames, (std::vector<int>{0, 1, 2}));

  data::Clip clamped = data::build_clip(drives[0], 2, tiny_config("clamp"));
  ASSERT_EQ(clamped.objects.size(), 2u);
  for (const auto& o : clamped.objects) {
    EXPECT_TRUE(o.clamped);
    EXPECT_GE(o.boxes.back().width(), 1.0f);
    EXPECT_GE(o.boxes.back().height(), 1.0f);
  }
}

TEST(EdgeInputs, FrameWith200ObjectsKeepsEveryObjectInIdOrder) {
  test::TempDir dir;
  std::string rows;
  for (int id = 200; id >= 1; --id)  // written in reverse: the clip orders by obj_id
    rows += "3 " + std::to_string(id) + " " + std::to_string(id % 30) + " 2 " + std::to_string(id % 30 + 5) + " 12 " +
            std::to_string(id % 2) + "\n";
  rows += "1 7 0 0 3 3 0\n";
  make_drive(dir, 4, 4, rows);
  auto drives = load(dir, tiny_config());
  data::Clip clip = data::build_clip(drives.at(0), 3, tiny_config());
  ASSERT_EQ(clip.objects.size(), 200u);
  for (size_t i = 0; i < clip.objects.size(); ++i) {
    const auto& o = clip.objects[i];
    EXPECT_EQ(o.obj_id, static_cast<int>(i) + 1);
    ASSERT_EQ(o.boxes.size(), 3u);
    EXPECT_EQ(o.observed, (std::vector<bool>{o.obj_id == 7, false, true}));  // frames 1, 2, 3
    EXPECT_EQ(o.label, o.obj_id % 2);
  }
  // obj 7 at frame 2: equally near its boxes at frames 1 and 3; the earlier one is held.
  EXPECT_EQ(clip.objects[6].boxes[1].x2, 3.0f);
}

// The data layer keeps boxes as annotated, also beyond the frame (40x20 here); they are scaled
// with the frame downstream, and ROI pooling clips them to the feature map.
TEST(EdgeInputs, BoxesOutsideTheImageAreKeptAsAnnotated) {
  test::TempDir dir;
  make_drive(dir, 2, 2, "1 1 -30 -10 500 300 1\n1 2 45 25 60 40 0\n");
  auto drives = load(dir, tiny_config());
  EXPECT_EQ(drives.at(0).image_width, 40);
  EXPECT_EQ(drives.at(0).image_height, 20);
  data::Clip clip = data::build_clip(drives.at(0), 1, tiny_config());
  ASSERT_EQ(clip.objects.size(), 2u);
  EXPECT_EQ(clip.objects[0].boxes.back().x1, -30.0f);
  EXPECT_EQ(clip.objects[0].boxes.back().x2, 500.0f);
  EXPECT_EQ(clip.objects[1].boxes.back().x1, 45.0f);  // wholly outside: still an object
  EXPECT_FALSE(clip.objects[1].clamped);
}

TEST(EdgeInputs, OxtsWithFewerRecordsThanFramesIsAnErrorNamingTheFolder) {
  test::TempDir dir;
  make_drive(dir, 5, 3, "4 1 1 1 9 9 1\n");
  try {
    load(dir, tiny_config());
    FAIL() << "expected an error";
  } catch (const Error& e) {
    std::string m = e.what();
    EXPECT_NE(m.find("2011_09_26_drive_0001_sync/oxts/data"), std::string::npos) << m;
    EXPECT_NE(m.find("expected an OXTS record per frame (5), found 3"), std::string::npos) << m;
  }
}

TEST(EdgeInputs, AnnotationNamingAFrameBeyondTheDriveIsAnErrorNamingTheFile) {
  test::TempDir dir;
  make_drive(dir, 4, 4, "1 1 1 1 9 9 1\n9 1 1 1 9 9 1\n");
  try {
    load(dir, tiny_config());
    FAIL() << "expected an error";
  } catch (const Error& e) {
    std::string m = e.what();
    EXPECT_NE(m.find(dir / "ann/0001.txt"), std::string::npos) << m;
    EXPECT_NE(m.find("annotated frame 9 has no image"), std::string::npos) << m;
  }
  // Without a raw folder (image-free runs) the drive simply extends to the last annotated frame.
  auto drives = data::load_drives(dir / "ann", "", tiny_config());
  EXPECT_EQ(drives.at(0).num_frames, 10);
  EXPECT_EQ(data::build_clip(drives.at(0), 9, tiny_config()).frames, (std::vector<int>{7, 8, 9}));
}

}  // namespace
}  // namespace toi
