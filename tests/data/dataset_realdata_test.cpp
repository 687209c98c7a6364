// Drives and clips from the real files of ../shared/data.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>

#include "core/error.h"
#include "core/text.h"
#include "data/dataset.h"
#include "test_util.h"

namespace toi::data {
namespace {

using test::shared;

TEST(RealDataDataset, LoadsTheTOIDrivesAndBuildsAClipPerAnnotatedFrame) {
  TOI_REQUIRE_SHARED_DATA();
  DataConfig c;
  auto drives = load_drives(shared("toi/annotation"), "", c);
  ASSERT_EQ(drives.size(), 14u);
  EXPECT_EQ(drives.front().id, "0001");
  EXPECT_EQ(drives.back().id, "0056");
  const Drive& d9 = drives[1];
  ASSERT_EQ(d9.id, "0009");
  EXPECT_EQ(d9.rows.size(), 2893u);
  EXPECT_EQ(d9.num_frames, 426);  // last annotated frame 425 + 1
  auto clips = build_clips(d9, c);
  ASSERT_EQ(clips.size(), 426u);
  size_t objects = 0, clamped = 0;
  for (const auto& clip : clips) {
    ASSERT_EQ(clip.frames.size(), 16u);
    objects += clip.objects.size();
    for (const auto& o : clip.objects) {
      ASSERT_EQ(o.boxes.size(), 16u);
      EXPECT_TRUE(o.observed.back());
      clamped += o.clamped;
    }
  }
  EXPECT_EQ(objects, 2893u);  // every row is the last-frame object of exactly one clip
  EXPECT_GE(clamped, 148u);   // 148 degenerate rows in 0009 (awk '$5<=$3 || $6<=$4')

  c.degenerate = "skip";
  size_t skipped = 0;
  for (const auto& clip : build_clips(d9, c)) skipped += clip.skipped_degenerate;
  EXPECT_EQ(skipped, 148u);
}

TEST(RealDataDataset, ReadsFramesImageSizeAndOxtsOfRawDrive0001) {
  TOI_REQUIRE_SHARED_DATA();
  // The shared raw drive 0001 holds only frames 0..5: annotate those (rows of the real 0001.txt).
  test::TempDir dir;
  const std::string src = shared("toi/annotation/0001.txt");
  const std::string text = read_file(src);
  std::string kept;
  for (const auto& line : split_lines(text))
    if (std::stoi(std::string(split_fields(line.text)[0])) <= 5)
      kept += std::string(line.text) + "\n";
  std::filesystem::create_directories(dir / "ann");
  std::ofstream(dir / "ann/0001.txt") << kept;

  DataConfig c;
  auto drives = load_drives(dir / "ann", shared("kitti/raw"), c);
  ASSERT_EQ(drives.size(), 1u);
  const Drive& d = drives[0];
  EXPECT_EQ(d.raw_dir, shared("kitti/raw/2011_09_26/2011_09_26_drive_0001_sync"));
  EXPECT_EQ(d.num_frames, 6);
  EXPECT_EQ(d.image_width, 497);  // the shared frames are downscaled to 497x150
  EXPECT_EQ(d.image_height, 150);
  ASSERT_EQ(d.yaw_rate_deg_s.size(), 108u);
  // 0000000000.txt: wu (23rd value) = -0.018809330937153 rad/s.
  EXPECT_NEAR(d.yaw_rate_deg_s[0], -0.018809330937153 * 180 / M_PI, 1e-9);
  Clip clip = build_clip(d, 5, c);
  EXPECT_EQ(clip.frames.front(), 0);
  EXPECT_DOUBLE_EQ(clip.yaw_rate_deg_s, d.yaw_rate_deg_s[0]);
  EXPECT_FALSE(clip.objects.empty());

  // The full 0001 annotation goes to frame 107, beyond the 6 shared images: refused.
  try {
    load_drives(shared("toi/annotation"), shared("kitti/raw"), c);
    FAIL() << "expected an error: frames without images";
  } catch (const Error& e) {
    EXPECT_EQ(e.file(), shared("toi/annotation") + "/0001.txt");
    EXPECT_NE(std::string(e.what()).find("has no image"), std::string::npos) << e.what();
  }
}

TEST(RealDataDataset, LoadsTheOhnBarDrives) {
  TOI_REQUIRE_SHARED_DATA();
  DataConfig c;
  c.format = "ohnbar";
  c.ohnbar_merge = "annotated";
  c.ohnbar_important_rank = 1;
  auto drives = load_drives(shared("ohnbar/annontations"), "", c);
  ASSERT_EQ(drives.size(), 8u);
  EXPECT_EQ(drives[6].id, "0084");
  EXPECT_EQ(drives[6].rows.size(), 291u);  // unique (frame, obj_id) of drive 0084 (awk)
  auto clips = build_clips(drives[6], c);
  EXPECT_FALSE(clips.empty());
  EXPECT_EQ(clips[1].end_frame - clips[0].end_frame, 10);  // every 10th frame

  // The default pchip merge: every frame of a track's extent (2,406 rows, 381 frames; see
  // RealDataOhnBar.DenseCountsOfBothMerges), so consecutive clips end on consecutive frames.
  DataConfig dense;
  dense.format = "ohnbar";
  auto dense_drives = load_drives(shared("ohnbar/annontations"), "", dense);
  ASSERT_EQ(dense_drives.size(), 8u);
  EXPECT_EQ(dense_drives[6].rows.size(), 2406u);
  auto dense_clips = build_clips(dense_drives[6], dense);
  EXPECT_EQ(dense_clips.size(), 381u);
  EXPECT_EQ(dense_clips[1].end_frame - dense_clips[0].end_frame, 1);
}

}  // namespace
}  // namespace toi::data
