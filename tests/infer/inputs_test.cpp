// Inputs of `toi predict`: boxes files (TOI, KITTI tracking) and drive folders, and the
// clear errors for bad inputs (another drive's boxes, frames missing, a corrupt PNG, a
// reused track id); and the tables it writes.
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>

#include <filesystem>
#include <fstream>

#include "core/error.h"
#include "core/fs.h"
#include "core/text.h"
#include "infer/boxes_file.h"
#include "infer/drive_folder.h"
#include "infer/writers.h"
#include "test_util.h"

namespace toi::infer {
namespace {

void write_text(const std::string& path, const std::string& text) { atomic_write(path, text); }

// A drive folder with `frames` small frames (frame numbers in `skip` left out), optional OXTS.
std::string make_drive(const test::TempDir& tmp, int frames, std::vector<int> skip = {}, bool oxts = true) {
  const std::string dir = tmp / "2011_09_26/2011_09_26_drive_0042_sync";
  make_dirs(dir + "/image_02/data");
  if (oxts) make_dirs(dir + "/oxts/data");
  for (int f = 0; f < frames; ++f) {
    if (std::find(skip.begin(), skip.end(), f) != skip.end()) continue;
    char name[32];
    std::snprintf(name, sizeof name, "%010d", f);
    cv::Mat img(30, 40, CV_8UC3, cv::Scalar(f * 10 % 255, 50, 100));
    cv::imwrite(dir + "/image_02/data/" + name + ".png", img);
    if (oxts) {
      std::string line;
      for (int i = 0; i < 30; ++i) line += (i == 22 ? std::to_string(0.01 * f) : std::string("0.5")) + " ";
      write_text(dir + "/oxts/data/" + name + ".txt", line + "\n");
    }
  }
  return dir;
}

TEST(BoxesFile, ReadsToiFormatGroupedByFrame) {
  test::TempDir tmp;
  write_text(tmp / "0042.txt", "0 2 10 10 20 20 1\n0 1 1 1 5 5 0\n3 2 11 10 21 20 0\n");
  const auto boxes = read_boxes_file(tmp / "0042.txt", "toi");
  ASSERT_EQ(boxes.frames.size(), 2u);
  EXPECT_EQ(boxes.last_frame, 3);
  ASSERT_EQ(boxes.at(0).size(), 2u);
  EXPECT_EQ(boxes.at(0)[0].track_id, 1);  // sorted by track id
  EXPECT_EQ(boxes.at(0)[1].label, 1);
  EXPECT_FLOAT_EQ(boxes.at(3)[0].box.x2, 21);
  EXPECT_TRUE(boxes.at(1).empty());
}

TEST(BoxesFile, ReadsKittiTrackingWithoutDontCare) {
  test::TempDir tmp;
  write_text(tmp / "0000.txt",
             "0 0 Van 0 0 -1.79 296.74 161.75 455.23 292.01 2.0 1.8 4.4 -4.5 1.8 13.4 -2.1\n"
             "0 -1 DontCare -1 -1 -10 219.3 188.5 245.5 218.6 -1 -1 -1 -1000 -1000 -1000 -10\n"
             "1 0 Van 0 0 -1.79 297.74 161.75 456.23 292.01 2.0 1.8 4.4 -4.5 1.8 13.4 -2.1\n");
  const auto boxes = read_boxes_file(tmp / "0000.txt", "kitti-tracking");
  ASSERT_EQ(boxes.at(0).size(), 1u);
  EXPECT_EQ(boxes.at(0)[0].label, -1);
  EXPECT_FLOAT_EQ(boxes.at(1)[0].box.x1, 297.74f);
}

TEST(BoxesFile, ReusedTrackIdInOneFrameIsAnError) {
  test::TempDir tmp;
  write_text(tmp / "b.txt", "4 7 10 10 20 20 1\n4 7 30 30 40 40 0\n");
  write_text(tmp / "k.txt",
             "4 7 Car 0 0 -1.79 10 10 20 20 2.0 1.8 4.4 -4.5 1.8 13.4 -2.1\n"
             "4 7 Car 0 0 -1.79 30 30 40 40 2.0 1.8 4.4 -4.5 1.8 13.4 -2.1\n");
  for (const auto& [file, format] : {std::pair{tmp / "b.txt", "toi"}, std::pair{tmp / "k.txt", "kitti-tracking"}}) {
    try {
      read_boxes_file(file, format);
      FAIL() << "expected toi::Error for " << format;
    } catch (const Error& e) {
      const std::string what = e.what();
      EXPECT_NE(what.find("frame 4"), std::string::npos) << what;
      EXPECT_NE(what.find(" 7"), std::string::npos) << what;
      EXPECT_EQ(e.file(), file);
    }
  }
}

TEST(BoxesFile, UnknownFormatAndParseErrorsAreErrors) {
  test::TempDir tmp;
  write_text(tmp / "b.txt", "0 1 10 10 20 20 1\n");
  EXPECT_THROW(read_boxes_file(tmp / "b.txt", "yolo"), Error);
  write_text(tmp / "c.txt", "0 1 10 10 20\n");
  EXPECT_THROW(read_boxes_file(tmp / "c.txt", "toi"), Error);
  EXPECT_THROW(read_boxes_file(tmp / "missing.txt", "toi"), Error);
}

TEST(BoxesFile, BoxesOfAnotherDriveAreRefused) {
  test::TempDir tmp;
  write_text(tmp / "0042.txt", "0 1 10 10 20 20 1\n9 1 10 10 20 20 1\n");
  const auto boxes = read_boxes_file(tmp / "0042.txt", "toi");
  EXPECT_NO_THROW(check_boxes_match_drive(boxes, 10, "0042"));
  try {
    check_boxes_match_drive(boxes, 5, "0042");
    FAIL() << "expected toi::Error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("frame 9 but the drive has 5 frames"), std::string::npos) << e.what();
  }
  try {
    check_boxes_match_drive(boxes, 10, "0001");
    FAIL() << "expected toi::Error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("annotation of drive 0042 but the frames are drive 0001"),
              std::string::npos)
        << e.what();
  }
}

TEST(DriveFolder, IdFromFolderName) {
  EXPECT_EQ(drive_id_of_folder("/x/2011_09_26/2011_09_26_drive_0009_sync"), "0009");
  EXPECT_EQ(drive_id_of_folder("/x/2011_09_26_drive_0009_sync/"), "0009");
  EXPECT_EQ(drive_id_of_folder("/x/mydrive"), "");
  EXPECT_EQ(drive_id_of_folder("drive_0012"), "0012");  // the stem of toi predict's own video
  EXPECT_EQ(drive_id_of_folder("/x/drive_12"), "");
  EXPECT_EQ(drive_id_of_folder("/x/mydrive_0012"), "");
}

TEST(DriveFolder, ReadsFramesSizeAndYawRate) {
  test::TempDir tmp;
  const auto dir = make_drive(tmp, 5);
  bool has_oxts = false;
  const auto drive = open_drive_folder(dir, &has_oxts);
  EXPECT_TRUE(has_oxts);
  EXPECT_EQ(drive.id, "0042");
  EXPECT_EQ(drive.num_frames, 5);
  EXPECT_EQ(drive.image_width, 40);
  EXPECT_EQ(drive.image_height, 30);
  ASSERT_EQ(drive.yaw_rate_deg_s.size(), 5u);
  EXPECT_NEAR(drive.yaw_rate_deg_s[3], 0.03 * 180 / M_PI, 1e-9);
}

TEST(DriveFolder, WithoutOxtsTheYawRateIsZero) {
  test::TempDir tmp;
  const auto dir = make_drive(tmp, 3, {}, false);
  bool has_oxts = true;
  const auto drive = open_drive_folder(dir, &has_oxts);
  EXPECT_FALSE(has_oxts);
  EXPECT_EQ(drive.yaw_rate_deg_s, std::vector<double>(3, 0.0));
}

TEST(DriveFolder, FramesMissingInTheMiddleAreAnError) {
  test::TempDir tmp;
  const auto dir = make_drive(tmp, 10, {5, 6, 7});
  try {
    open_drive_folder(dir);
    FAIL() << "expected toi::Error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("frame 0000000005.png is missing (found 0..4, 8..9)"),
              std::string::npos)
        << e.what();
  }
}

TEST(DriveFolder, CorruptFirstFrameIsAnError) {
  test::TempDir tmp;
  const auto dir = make_drive(tmp, 3);
  write_text(dir + "/image_02/data/0000000000.png", "\x89PNG\r\n\x1a\n but then garbage");
  EXPECT_THROW(open_drive_folder(dir), Error);
}

TEST(DriveFolder, NotADriveIsAnError) {
  test::TempDir tmp;
  EXPECT_THROW(open_drive_folder(tmp / "nothing"), Error);
}

FrameResult sample_frame() {
  FrameResult f;
  f.frame = 12;
  f.intention = -1;
  f.yaw_rate_deg_s = -3.5;
  auto object = [](int id, data::Box box, float score, bool important, float gate_p, float gate_pc, int label) {
    ObjectScore o;
    o.track_id = id, o.box = box, o.score = score, o.important = important;
    o.gate_p = gate_p, o.gate_pc = gate_pc, o.label = label;
    return o;
  };
  f.objects.push_back(object(3, {1.5f, 2, 30, 40}, 0.75f, true, 0.8f, 0.001f, 1));
  f.objects.push_back(object(5, {10, 20, 30, 40}, 0.25f, false, -1, -1, -1));
  return f;
}

TEST(Writers, JsonLinesHaveEveryField) {
  const std::string text = to_jsonl({sample_frame()});
  const auto lines = split_lines(text);
  ASSERT_EQ(lines.size(), 2u);
  const auto a = nlohmann::json::parse(lines[0].text);
  EXPECT_EQ(a["frame"], 12);
  EXPECT_EQ(a["obj_id"], 3);
  EXPECT_FLOAT_EQ(a["box"][0].get<float>(), 1.5f);
  EXPECT_FLOAT_EQ(a["score"].get<float>(), 0.75f);
  EXPECT_EQ(a["important"], true);
  EXPECT_FLOAT_EQ(a["gate_pc"].get<float>(), 0.001f);
  EXPECT_EQ(a["intention"], "right");
  EXPECT_EQ(a["label"], 1);
  const auto b = nlohmann::json::parse(lines[1].text);
  EXPECT_TRUE(b["gate_p"].is_null());
  EXPECT_TRUE(b["label"].is_null());
}

TEST(Writers, CsvHasHeaderAndOneRowPerObject) {
  const std::string text = to_csv({sample_frame()});
  const auto lines = split_lines(text);
  ASSERT_EQ(lines.size(), 3u);
  EXPECT_EQ(lines[0].text, "frame,obj_id,x1,y1,x2,y2,score,important,gate_p,gate_pc,intention,yaw_rate_deg_s,label,reason");
  EXPECT_EQ(lines[1].text, "12,3,1.5,2,30,40,0.75,1,0.800000012,0.00100000005,right,-3.5,1,");
  EXPECT_EQ(lines[2].text, "12,5,10,20,30,40,0.25,0,,,right,-3.5,,");
}

// A frame whose model gives reasons: the important object's reason and every contribution.
FrameResult reasoned_frame() {
  FrameResult f = sample_frame();
  f.reason_names = {"intention", "semantic", "traffic_rule"};
  f.objects[0].reason = "semantic";
  f.objects[0].contributions = {0.5f, 1.25f, -0.5f};
  f.objects[1].contributions = {0.0f, -0.25f, 0.125f};
  return f;
}

TEST(Writers, ReasonsAndContributionsInBothTables) {
  const std::string json_text = to_jsonl({reasoned_frame()}), plain = to_jsonl({sample_frame()});
  const std::string csv_text = to_csv({reasoned_frame()});
  const auto json = split_lines(json_text);
  const auto a = nlohmann::json::parse(json[0].text), b = nlohmann::json::parse(json[1].text);
  EXPECT_EQ(a["reason"], "semantic");
  EXPECT_FLOAT_EQ(a["contributions"]["semantic"].get<float>(), 1.25f);
  EXPECT_TRUE(b["reason"].is_null());
  EXPECT_FLOAT_EQ(b["contributions"]["traffic_rule"].get<float>(), 0.125f);
  EXPECT_FALSE(nlohmann::json::parse(split_lines(plain)[0].text).contains("contributions"));
  const auto csv = split_lines(csv_text);
  EXPECT_EQ(csv[0].text, "frame,obj_id,x1,y1,x2,y2,score,important,gate_p,gate_pc,intention,yaw_rate_deg_s,label,reason,"
                         "contrib_intention,contrib_semantic,contrib_traffic_rule");
  EXPECT_EQ(csv[1].text, "12,3,1.5,2,30,40,0.75,1,0.800000012,0.00100000005,right,-3.5,1,semantic,0.5,1.25,-0.5");
  EXPECT_EQ(csv[2].text, "12,5,10,20,30,40,0.25,0,,,right,-3.5,,,0,-0.25,0.125");
}

}  // namespace
}  // namespace toi::infer
