// Drives and clips on hand-made data: hold-nearest boxes, observed flags, repeated first
// frame, E from the clip's first frame, both degenerate policies, folder loading.
#include "data/dataset.h"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>

#include "core/error.h"
#include "test_util.h"

namespace toi::data {
namespace {

AnnotationRow row(int frame, int obj, float x1, float y1, float x2, float y2, int label = 0) {
  return AnnotationRow{frame, obj, Box{x1, y1, x2, y2}, label};
}

// A box whose x1 encodes the frame it was annotated at: hold-nearest is then visible.
AnnotationRow at(int frame, int obj, int label = 0) {
  return row(frame, obj, 100.f * obj + frame, 50, 100.f * obj + frame + 20, 80, label);
}

// Ten frames, yaw rate 10 * frame deg/s. Tracks:
//   1: frames 2, 5, 8          (gaps on both sides, label 1 at frame 8)
//   2: frame 8 only, zero width (degenerate)
//   3: frames 4, 6, 8          (frame 5 is equidistant from 4 and 6)
//   4: frames 3, 6 (degenerate), 8
//   5: frame 2 only            (not in the last frame: not an object of the clip)
Drive hand_made_drive() {
  Drive d;
  d.id = "0042";
  d.annotation_file = "hand.txt";
  d.num_frames = 10;
  for (int f = 0; f < 10; ++f) d.yaw_rate_deg_s.push_back(10.0 * f);
  d.rows = {at(2, 1), at(2, 5), at(3, 4), at(4, 3), at(5, 1), at(6, 3),
            row(6, 4, 400, 50, 400, 90), at(8, 1, 1), row(8, 2, 300, 60, 300, 70),
            at(8, 3), at(8, 4)};
  return d;
}

DataConfig config_with(int T, const std::string& degenerate = "clamp") {
  DataConfig c;
  c.clip_length = T;
  c.degenerate = degenerate;
  return c;
}

const ClipObject& object(const Clip& clip, int obj_id) {
  for (const auto& o : clip.objects)
    if (o.obj_id == obj_id) return o;
  throw Error("no object " + std::to_string(obj_id));
}

// The frame a held box came from (see `at`).
int source_frame(const Box& b, int obj) { return static_cast<int>(std::lround(b.x1 - 100.f * obj)); }

TEST(BuildClip, HoldsTheNearestBoxAndFlagsObservations) {
  const Drive d = hand_made_drive();
  Clip clip = build_clip(d, 8, config_with(6));
  EXPECT_EQ(clip.drive_id, "0042");
  EXPECT_EQ(clip.end_frame, 8);
  EXPECT_EQ(clip.frames, (std::vector<int>{3, 4, 5, 6, 7, 8}));
  ASSERT_EQ(clip.objects.size(), 4u);  // objects 1..4 of frame 8; object 5 is not in it
  EXPECT_EQ(clip.objects[0].obj_id, 1);
  EXPECT_EQ(clip.objects[3].obj_id, 4);

  const auto& o1 = object(clip, 1);
  ASSERT_EQ(o1.boxes.size(), 6u);
  std::vector<int> src;
  for (const auto& b : o1.boxes) src.push_back(source_frame(b, 1));
  // frame 3 -> 2 (1 away, 5 is 2 away); 4 -> 5; 5 observed; 6 -> 5; 7 -> 8; 8 observed.
  EXPECT_EQ(src, (std::vector<int>{2, 5, 5, 5, 8, 8}));
  EXPECT_EQ(o1.observed, (std::vector<bool>{false, false, true, false, false, true}));
  EXPECT_EQ(o1.label, 1);
  EXPECT_FALSE(o1.clamped);

  const auto& o3 = object(clip, 3);
  src.clear();
  for (const auto& b : o3.boxes) src.push_back(source_frame(b, 3));
  // frame 3 -> 4 (the only earlier box is none); 5 is a tie between 4 and 6: the earlier wins.
  EXPECT_EQ(src, (std::vector<int>{4, 4, 4, 6, 6, 8}));
  EXPECT_EQ(o3.observed, (std::vector<bool>{false, true, false, true, false, true}));
  EXPECT_EQ(o3.label, 0);
}

TEST(BuildClip, RepeatsFrameZeroBeforeTheDriveStartAndTakesEAtTheFirstFrame) {
  const Drive d = hand_made_drive();
  Clip clip = build_clip(d, 2, config_with(6));
  EXPECT_EQ(clip.frames, (std::vector<int>{0, 0, 0, 0, 1, 2}));
  EXPECT_DOUBLE_EQ(clip.yaw_rate_deg_s, 0.0);  // yaw at frame 0
  ASSERT_EQ(clip.objects.size(), 2u);           // objects 1 and 5 at frame 2
  for (const auto& o : clip.objects) {
    EXPECT_EQ(o.observed, (std::vector<bool>{false, false, false, false, false, true}));
    for (const auto& b : o.boxes) EXPECT_EQ(source_frame(b, o.obj_id), 2);
  }
  EXPECT_DOUBLE_EQ(build_clip(d, 8, config_with(6)).yaw_rate_deg_s, 30.0);   // first frame 3
  EXPECT_DOUBLE_EQ(build_clip(d, 8, config_with(1)).yaw_rate_deg_s, 80.0);   // T = 1: frame 8
  EXPECT_DOUBLE_EQ(build_clip(d, 8, config_with(16)).yaw_rate_deg_s, 0.0);  // starts at 0

  Drive no_oxts = d;
  no_oxts.yaw_rate_deg_s.clear();
  EXPECT_DOUBLE_EQ(build_clip(no_oxts, 8, config_with(6)).yaw_rate_deg_s, 0.0);
}

TEST(BuildClip, ClampPolicyGrowsDegenerateBoxesAndFlagsThem) {
  const Drive d = hand_made_drive();
  DataConfig c = config_with(6, "clamp");
  c.min_box_px = 2.0;
  Clip clip = build_clip(d, 8, c);
  EXPECT_EQ(clip.skipped_degenerate, 0);
  ASSERT_EQ(clip.objects.size(), 4u);
  const auto& o2 = object(clip, 2);
  EXPECT_TRUE(o2.clamped);
  for (const auto& b : o2.boxes) {  // 300..300 -> 299..301 about its centre; height unchanged
    EXPECT_FLOAT_EQ(b.x1, 299.f);
    EXPECT_FLOAT_EQ(b.x2, 301.f);
    EXPECT_FLOAT_EQ(b.y1, 60.f);
    EXPECT_FLOAT_EQ(b.y2, 70.f);
  }
  EXPECT_EQ(o2.observed.back(), true);
  const auto& o4 = object(clip, 4);  // its frame-6 box (held at 5, 6, 7) is clamped
  EXPECT_TRUE(o4.clamped);
  EXPECT_FLOAT_EQ(o4.boxes[3].x1, 399.f);
  EXPECT_FLOAT_EQ(o4.boxes[3].x2, 401.f);
  EXPECT_TRUE(o4.observed[3]);
  EXPECT_FALSE(object(clip, 1).clamped);
  for (const auto& o : clip.objects)
    for (const auto& b : o.boxes) EXPECT_FALSE(too_small(b, 2.0));
}

TEST(BuildClip, SkipPolicyDropsDegenerateObjectsAndIgnoresDegenerateBoxes) {
  const Drive d = hand_made_drive();
  Clip clip = build_clip(d, 8, config_with(6, "skip"));
  EXPECT_EQ(clip.skipped_degenerate, 1);  // object 2
  ASSERT_EQ(clip.objects.size(), 3u);
  EXPECT_THROW(object(clip, 2), Error);
  const auto& o4 = object(clip, 4);
  EXPECT_FALSE(o4.clamped);
  std::vector<int> src;
  for (const auto& b : o4.boxes) src.push_back(source_frame(b, 4));
  // Track 4 without its degenerate frame-6 box: boxes at 3 and 8 (frame 6 is nearer to 8).
  EXPECT_EQ(src, (std::vector<int>{3, 3, 3, 8, 8, 8}));
  EXPECT_EQ(o4.observed, (std::vector<bool>{true, false, false, false, false, true}));
}

TEST(BuildClip, RefusesBadEndFramesAndConfig) {
  const Drive d = hand_made_drive();
  EXPECT_THROW(build_clip(d, 7, config_with(6)), Error);   // not annotated
  EXPECT_THROW(build_clip(d, 10, config_with(6)), Error);  // outside the drive
  EXPECT_THROW(build_clip(d, -1, config_with(6)), Error);
  EXPECT_THROW(build_clip(d, 8, config_with(0)), Error);
  DataConfig c = config_with(6);
  c.min_box_px = 0;
  EXPECT_THROW(build_clip(d, 8, c), Error);
  c = config_with(6);
  c.degenerate = "keep";
  EXPECT_THROW(build_clip(d, 8, c), Error);
}

TEST(BuildClips, OneClipPerAnnotatedFrameMatchingBuildClip) {
  const Drive d = hand_made_drive();
  const DataConfig c = config_with(4);
  auto clips = build_clips(d, c);
  ASSERT_EQ(clips.size(), 6u);  // frames 2 3 4 5 6 8
  std::vector<int> ends;
  for (const auto& clip : clips) ends.push_back(clip.end_frame);
  EXPECT_EQ(ends, (std::vector<int>{2, 3, 4, 5, 6, 8}));
  for (const auto& clip : clips) {
    Clip single = build_clip(d, clip.end_frame, c);
    ASSERT_EQ(single.objects.size(), clip.objects.size());
    for (size_t i = 0; i < clip.objects.size(); ++i) {
      EXPECT_EQ(single.objects[i].observed, clip.objects[i].observed);
      EXPECT_FLOAT_EQ(single.objects[i].boxes[0].x1, clip.objects[i].boxes[0].x1);
    }
    EXPECT_EQ(clip.frames.size(), 4u);
  }
}

TEST(ClampBox, GrowsOnlyShortSidesAboutTheirCentre) {
  Box b = clamp_box(Box{10, 20, 10.5f, 40}, 1.0);
  EXPECT_FLOAT_EQ(b.x1, 9.75f);
  EXPECT_FLOAT_EQ(b.x2, 10.75f);
  EXPECT_FLOAT_EQ(b.y1, 20.f);
  EXPECT_FLOAT_EQ(b.y2, 40.f);
  EXPECT_TRUE(too_small(Box{0, 0, 5, 0}, 1.0));
  EXPECT_TRUE(too_small(Box{0, 0, 0.5f, 5}, 1.0));
  EXPECT_FALSE(too_small(Box{0, 0, 1, 1}, 1.0));
}

// ---- folders ----------------------------------------------------------------------------

// The first 33 bytes of a PNG: signature and IHDR chunk (the reader needs no more).
std::string png_header(uint32_t w, uint32_t h) {
  std::string s = "\x89PNG\r\n\x1a\n";
  s += std::string("\0\0\0\x0d", 4) + "IHDR";
  for (uint32_t v : {w, h})
    for (int shift = 24; shift >= 0; shift -= 8) s += static_cast<char>((v >> shift) & 0xff);
  s += std::string("\x08\x02\0\0\0", 5) + std::string(4, '\0');
  return s;
}

std::string oxts_line(double wu) {
  std::string s;
  for (int i = 0; i < 30; ++i) s += (i == 22 ? std::to_string(wu) : "0") + (i < 29 ? " " : "\n");
  return s;
}

std::string frame_name(int f, const char* ext) {
  char name[32];
  std::snprintf(name, sizeof name, "%010d.%s", f, ext);
  return name;
}

TEST(ReadPngSize, ReadsIhdrAndRefusesOtherFiles) {
  test::TempDir dir;
  test::write_bytes(dir / "a.png", png_header(497, 150));
  EXPECT_EQ(read_png_size(dir / "a.png"), (std::pair<int, int>{497, 150}));
  test::write_bytes(dir / "b.png", "not a png at all, just text");
  EXPECT_THROW(read_png_size(dir / "b.png"), Error);
  test::write_bytes(dir / "c.png", "\x89PNG");
  EXPECT_THROW(read_png_size(dir / "c.png"), Error);
  EXPECT_THROW(read_png_size(dir / "missing.png"), Error);
}

TEST(LoadDrives, ReadsTOIFolderWithAndWithoutRaw) {
  test::TempDir dir;
  test::write_bytes(dir / "ann/0001.txt", "0 1 10 10 50 50 1\n2 1 12 10 52 50 0\n1 2 5 5 5 9 0\n");
  test::write_bytes(dir / "ann/0002.txt", "4 7 1 1 9 9 0\n");
  test::write_bytes(dir / "ann/README.md", "ignored\n");
  const std::string raw1 = dir / "raw/2011_09_26/2011_09_26_drive_0001_sync";
  for (int f = 0; f < 5; ++f) {
    test::write_bytes(raw1 + "/image_02/data/" + frame_name(f, "png"), png_header(640, 200));
    test::write_bytes(raw1 + "/oxts/data/" + frame_name(f, "txt"), oxts_line(0.01 * f));
  }
  test::write_bytes(dir / "raw/2011_09_28/2011_09_28_drive_0002_sync/oxts/data/" + frame_name(0, "txt"), oxts_line(0));

  DataConfig c;
  auto plain = load_drives(dir / "ann", "", c);
  ASSERT_EQ(plain.size(), 2u);
  EXPECT_EQ(plain[0].id, "0001");
  EXPECT_EQ(plain[0].num_frames, 3);  // last annotated frame + 1
  EXPECT_EQ(plain[0].image_width, 1242);
  EXPECT_EQ(plain[0].image_height, 375);
  EXPECT_TRUE(plain[0].raw_dir.empty());
  EXPECT_TRUE(plain[0].yaw_rate_deg_s.empty());
  // Rows sorted by (frame, obj_id).
  EXPECT_EQ(plain[0].rows[1].frame, 1);
  EXPECT_EQ(plain[0].rows[1].obj_id, 2);
  EXPECT_EQ(plain[0].annotated_frames(), (std::vector<int>{0, 1, 2}));

  // 0002's raw folder is under another date with OXTS only: frames 4 + 1 need 5 OXTS records.
  EXPECT_THROW(load_drives(dir / "ann", dir / "raw", c), Error);
  for (int f = 1; f < 5; ++f)
    test::write_bytes(dir / "raw/2011_09_28/2011_09_28_drive_0002_sync/oxts/data/" + frame_name(f, "txt"), oxts_line(0));
  auto drives = load_drives(dir / "ann", dir / "raw", c);
  ASSERT_EQ(drives.size(), 2u);
  EXPECT_EQ(drives[0].raw_dir, raw1);
  EXPECT_EQ(drives[0].num_frames, 5);  // from image_02/data
  EXPECT_EQ(drives[0].image_width, 640);
  EXPECT_EQ(drives[0].image_height, 200);
  ASSERT_EQ(drives[0].yaw_rate_deg_s.size(), 5u);
  EXPECT_NEAR(drives[0].yaw_rate_deg_s[3], 0.03 * 180 / M_PI, 1e-9);
  EXPECT_EQ(drives[0].image_path(3), raw1 + "/image_02/data/0000000003.png");
  EXPECT_EQ(drives[1].num_frames, 5);
  EXPECT_EQ(drives[1].image_width, 1242);  // no images: the default size

  // A clip of the loaded drive takes E from the OXTS of its first frame.
  c.clip_length = 2;
  EXPECT_NEAR(build_clip(drives[0], 2, c).yaw_rate_deg_s, 0.01 * 180 / M_PI, 1e-9);

  // Ambiguous: 0002 under two dates other than 2011_09_26.
  std::filesystem::create_directories(dir / "raw/2011_09_29/2011_09_29_drive_0002_sync");
  EXPECT_THROW(load_drives(dir / "ann", dir / "raw", c), Error);
}

TEST(LoadDrives, RefusesFramesWithoutImagesGapsAndBadFolders) {
  test::TempDir dir;
  test::write_bytes(dir / "ann/0001.txt", "0 1 10 10 50 50 1\n3 1 12 10 52 50 0\n");
  const std::string raw1 = dir / "raw/2011_09_26/2011_09_26_drive_0001_sync";
  for (int f : {0, 1, 2}) test::write_bytes(raw1 + "/image_02/data/" + frame_name(f, "png"), png_header(64, 32));
  DataConfig c;
  try {
    load_drives(dir / "ann", dir / "raw", c);
    FAIL() << "expected an error: frame 3 has no image";
  } catch (const Error& e) {
    EXPECT_EQ(e.file(), dir / "ann/0001.txt");
    EXPECT_NE(std::string(e.what()).find("frame 3 has no image"), std::string::npos) << e.what();
  }
  test::write_bytes(raw1 + "/image_02/data/" + frame_name(4, "png"), png_header(64, 32));  // gap at 3
  EXPECT_THROW(load_drives(dir / "ann", dir / "raw", c), Error);
  EXPECT_THROW(load_drives(dir / "nothing", "", c), Error);
  std::filesystem::create_directories(dir / "empty");
  EXPECT_THROW(load_drives(dir / "empty", "", c), Error);
  c.format = "ohnbar";
  EXPECT_THROW(load_drives(dir / "ann", "", c), Error);  // no subject folders
  test::write_bytes(dir / "ann/0009.txt", "0 1 1 1 2 2 3\n");
  c.format = "toi";
  EXPECT_THROW(load_drives(dir / "ann", "", c), Error);  // label 3
}

TEST(LoadDrives, ReadsOhnBarSubjects) {
  test::TempDir dir;
  test::write_bytes(dir / "S1/2011_09_26_drive_0005_sync1.txt", "0 1 10 20 30 40 1\n10 1 12 20 30 40 2\n");
  test::write_bytes(dir / "S2/2011_09_26_drive_0005_sync.txt", "0 1 10 20 30 40 1\n10 1 12 20 30 40 3\n");
  test::write_bytes(dir / "S2/2011_09_26_drive_0014_sync.txt", "20 3 10 20 30 40 2\n");
  DataConfig c;
  c.format = "ohnbar";
  c.ohnbar_merge = "annotated";
  c.ohnbar_important_rank = 1;
  auto drives = load_drives(dir.str(), "", c);
  ASSERT_EQ(drives.size(), 2u);
  EXPECT_EQ(drives[0].id, "0005");
  ASSERT_EQ(drives[0].rows.size(), 2u);
  EXPECT_EQ(drives[0].rows[0].label, 1);
  EXPECT_EQ(drives[0].rows[1].label, 0);  // median of 2, 3 is 2
  EXPECT_EQ(drives[0].num_frames, 11);
  EXPECT_EQ(drives[1].rows[0].label, 0);
  c.ohnbar_important_rank = 2;
  EXPECT_EQ(load_drives(dir.str(), "", c)[1].rows[0].label, 1);
}

// data.sources: more folders beside the scored one, prefixed, weighted, in training only; the
// bad cases (no folder, a weight <= 0, a shared id) are errors naming the entry.
TEST(LoadSources, AddsPrefixedWeightedTrainOnlyDrives) {
  test::TempDir dir;
  test::write_bytes(dir / "ann/0001.txt", "0 1 10 10 50 50 1\n");
  test::write_bytes(dir / "ann/0002.txt", "0 1 10 10 50 50 0\n");
  test::write_bytes(dir / "ob/S1/2011_09_26_drive_0001_sync.txt", "0 1 10 20 30 40 1\n");
  DataConfig c;
  c.drives = {"0002"};  // applies to the scored folder only
  SourceConfig ob;
  ob.dir = dir / "ob";
  ob.format = "ohnbar";
  ob.weight = 0.25;
  c.sources = {ob};
  auto drives = load_sources(dir / "ann", "", c);
  ASSERT_EQ(drives.size(), 2u);
  EXPECT_EQ(drives[0].id, "0002");
  EXPECT_FALSE(drives[0].train_only());
  EXPECT_EQ(drives[1].id, "ohnbar-0001");
  EXPECT_TRUE(drives[1].train_only());
  EXPECT_DOUBLE_EQ(drives[1].weight, 0.25);
  EXPECT_DOUBLE_EQ(build_clips(drives[1], c).at(0).weight, 0.25);
  EXPECT_DOUBLE_EQ(build_clips(drives[0], c).at(0).weight, 1.0);

  auto message = [&](DataConfig bad) {
    try {
      load_sources(dir / "ann", "", bad);
    } catch (const Error& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  DataConfig shared = c;
  shared.drives.clear();
  shared.sources[0] = SourceConfig{};
  shared.sources[0].dir = dir / "ann";
  EXPECT_EQ(message(shared), "");  // the same folder again: the default prefix "toi-" keeps it apart
  test::write_bytes(dir / "ann2/01.txt", "0 1 10 10 50 50 0\n");
  shared.sources[0].dir = dir / "ann2";
  shared.sources[0].prefix = "00";  // "00" + "01" is a scored drive's id
  EXPECT_NE(message(shared).find("drive id '0001' is also a drive of"), std::string::npos) << message(shared);
  DataConfig missing = c;
  missing.sources[0].dir = dir / "nowhere";
  EXPECT_NE(message(missing).find("data.sources[0]"), std::string::npos);
  EXPECT_NE(message(missing).find("does not exist"), std::string::npos);
  DataConfig weightless = c;
  weightless.sources[0].weight = 0;
  EXPECT_NE(message(weightless).find("weight > 0"), std::string::npos);
}

// The defaults (pchip, rank <= 2) on the same files. Track 1 of 0005: S1 ranks 1 then 2 at
// frames 0, 10 (1 + f/10: 1 on f 0..4, 2 on f 5..10, 1.5 rounding up); S2 1 then 3 (1 + f/5:
// 1 on f 0..2, 2 on 3..7, 3 on 8..10). Median rounded up: f 0..2 -> 1; 3..4 {1,2} -> 2;
// 5..7 -> 2; 8..10 {2,3} -> 3. Important (<= 2) on frames 0..7.
TEST(LoadDrives, OhnBarDefaultsArePchipAndRank2) {
  test::TempDir dir;
  test::write_bytes(dir / "S1/2011_09_26_drive_0005_sync1.txt", "0 1 10 20 30 40 1\n10 1 12 20 30 40 2\n");
  test::write_bytes(dir / "S2/2011_09_26_drive_0005_sync.txt", "0 1 10 20 30 40 1\n10 1 12 20 30 40 3\n");
  test::write_bytes(dir / "S2/2011_09_26_drive_0014_sync.txt", "20 3 10 20 30 40 2\n");
  DataConfig c;
  c.format = "ohnbar";
  EXPECT_EQ(c.ohnbar_merge, "pchip");
  EXPECT_EQ(c.ohnbar_important_rank, 2);
  auto drives = load_drives(dir.str(), "", c);
  ASSERT_EQ(drives.size(), 2u);
  ASSERT_EQ(drives[0].rows.size(), 11u);
  for (int f = 0; f <= 10; ++f) {
    EXPECT_EQ(drives[0].rows[f].frame, f);
    EXPECT_EQ(drives[0].rows[f].label, f <= 7 ? 1 : 0) << f;
  }
  EXPECT_FLOAT_EQ(drives[0].rows[5].box.x1, 11);  // x 10 -> 12 over frames 0..10
  EXPECT_EQ(drives[0].num_frames, 11);
  // Every frame of the track is annotated, so there is a clip per frame.
  auto clips = build_clips(drives[0], c);
  ASSERT_EQ(clips.size(), 11u);
  EXPECT_EQ(clips[4].end_frame, 4);
  ASSERT_EQ(clips[4].objects.size(), 1u);
  EXPECT_EQ(drives[1].rows.size(), 1u);  // one annotation: one frame
  EXPECT_EQ(drives[1].rows[0].label, 1);
  c.ohnbar_merge = "linear";
  EXPECT_THROW(load_drives(dir.str(), "", c), Error);
}

TEST(LoadDrives, DataDrivesKeepsOnlyTheListedDrivesAndNamesAMissingOne) {
  test::TempDir dir;
  test::write_bytes(dir / "ann/0001.txt", "0 1 10 10 50 50 1\n");
  test::write_bytes(dir / "ann/0002.txt", "0 1 10 10 50 50 0\n");
  test::write_bytes(dir / "ann/0003.txt", "0 1 10 10 50 50 1\n");
  DataConfig c;
  c.drives = {"0003", "0001"};
  const auto drives = load_drives(dir / "ann", "", c);
  ASSERT_EQ(drives.size(), 2u);
  EXPECT_EQ(drives[0].id, "0001");  // the folder's order, not the list's
  EXPECT_EQ(drives[1].id, "0003");
  c.drives = {"0001", "0009"};
  try {
    load_drives(dir / "ann", "", c);
    FAIL() << "expected an error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("data.drives names drive '0009'"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace toi::data
