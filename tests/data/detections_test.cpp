// Detection readers (the tracker's input): MOT det.txt and KITTI lines with a score.
#include <gtest/gtest.h>

#include "core/error.h"
#include "core/text.h"
#include "data/parsers.h"
#include "test_util.h"

namespace toi::data {
namespace {

// The message of the toi::Error that `f` throws ("" when it throws none).
template <class F>
std::string error_of(F f) {
  try {
    f();
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

TEST(Detections, MotRowsParseWithZeroBasedFrames) {
  const auto d = parse_mot_detections("1,-1,10,20,30,40,0.9,-1,-1,-1\n3,-1,0,0,5,5,0.25\n", "det.txt");
  ASSERT_EQ(d.size(), 2u);
  EXPECT_EQ(d[0].frame, 0);
  EXPECT_FLOAT_EQ(d[0].box.x2, 40);
  EXPECT_FLOAT_EQ(d[0].box.y2, 60);
  EXPECT_DOUBLE_EQ(d[0].score, 0.9);
  EXPECT_EQ(d[1].frame, 2);
}

TEST(Detections, BadRowsNameFileLineAndWhatWasExpected) {
  EXPECT_NE(error_of([] { parse_mot_detections("1,-1,0,0,nan,5,0.5\n", "det.txt"); }).find("det.txt:1"), std::string::npos);
  EXPECT_NE(error_of([] { parse_mot_detections("1,-1,0,0,-3,5,0.5\n", "det.txt"); }).find("> 0"), std::string::npos);
  EXPECT_NE(error_of([] { parse_mot_detections("1,-1,0,0,3,5,1.5\n", "det.txt"); }).find("score in [0, 1]"), std::string::npos);
  EXPECT_NE(error_of([] { parse_mot_detections("1,-1,0,0,3,5\n", "det.txt"); }).find("7 to 10 columns"), std::string::npos);
  const std::string order = error_of([] { parse_mot_detections("5,-1,0,0,3,5,0.5\n3,-1,0,0,3,5,0.5\n", "det.txt"); });
  EXPECT_NE(order.find("det.txt:2"), std::string::npos) << order;
  EXPECT_NE(order.find("frame 3 after frame 5"), std::string::npos) << order;
}

TEST(Detections, KittiLinesWithAScoreKeepTheType) {
  const std::string text =
      "0 -1 Car 0 0 -10 100 120 180 200 -1 -1 -1 -1000 -1000 -1000 -10 0.87\n"
      "0 -1 DontCare -1 -1 -10 1 1 5 5 -1 -1 -1 -1000 -1000 -1000 -10 0.5\n"
      "1 -1 Pedestrian 0 0 -10 300 100 330 180 -1 -1 -1 -1000 -1000 -1000 -10 0.6\n";
  const auto d = parse_kitti_detections(text, "det_kitti.txt");
  ASSERT_EQ(d.size(), 2u);
  EXPECT_EQ(d[0].type, "Car");
  EXPECT_FLOAT_EQ(d[0].box.x2, 180);
  EXPECT_DOUBLE_EQ(d[0].score, 0.87);
  EXPECT_EQ(d[1].frame, 1);
  EXPECT_NE(error_of([] { parse_kitti_detections("0 -1 Tank 0 0 0 1 1 5 5 0 0 0 0 0 0 0 0.5\n", "k.txt"); }).find("k.txt:1"),
            std::string::npos);
  EXPECT_NE(error_of([] { parse_detections("", "x.txt", "yolo"); }).find("expected mot or kitti"), std::string::npos);
}

TEST(Detections, WrittenRowsReadBack) {
  std::vector<Detection> d = {{0, Box{1.5f, 2.25f, 11.5f, 22.25f}, 0.75, ""}, {4, Box{0, 0, 3, 4}, 1.0, ""}};
  const auto back = parse_mot_detections(mot_detection_rows(d), "w.txt");
  ASSERT_EQ(back.size(), 2u);
  EXPECT_EQ(back[1].frame, 4);
  EXPECT_NEAR(back[0].box.x1, 1.5, 0.01);
  EXPECT_NEAR(back[0].box.y2, 22.25, 0.01);
  EXPECT_DOUBLE_EQ(back[0].score, 0.75);
}

TEST(RealDataDetections, Mot15PublicDetectionsParse) {
  TOI_REQUIRE_SHARED_DATA();
  const std::string root = test::shared_data_dir() + "/mot15/";
  const auto kitti = parse_mot_detections(read_file(root + "KITTI-17/det/det.txt"), "KITTI-17/det.txt");
  const auto eth = parse_mot_detections(read_file(root + "ETH-Sunnyday/det/det.txt"), "ETH-Sunnyday/det.txt");
  EXPECT_EQ(kitti.size(), 592u);
  EXPECT_EQ(eth.size(), 2176u);
  EXPECT_EQ(kitti.front().frame, 0);
}

}  // namespace
}  // namespace toi::data
