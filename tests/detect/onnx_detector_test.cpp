// The ONNX detector front end: letterboxing, the two YOLO output layouts, the road-user class
// filter, clipping, class-wise NMS, and clear errors. The networks are tiny fixtures whose output
// is a known tensor (make_yolo_fixture.py), so every expected box is written out by hand.
#include <gtest/gtest.h>

#include <opencv2/dnn.hpp>

#include <cmath>
#include <cstdlib>
#include <fstream>
#include <functional>
#include <string>
#include <utility>
#include <vector>

#include "config/experiment.h"
#include "core/error.h"
#include "detect/onnx_detector.h"
#include "test_util.h"

namespace toi::detect {
namespace {

const std::string kFixtures = std::string(TOI_SOURCE_DIR) + "/tests/detect/fixtures/";

// COCO class ids used below.
constexpr int kPerson = 0, kBicycle = 1, kCar = 2, kMotorcycle = 3, kBus = 5, kTrain = 6, kTruck = 7, kDog = 16;

// One raw candidate: (cx, cy, w, h) in the 640 x 640 letterboxed input, objectness, class scores.
struct RawCandidate {
  float cx, cy, w, h, objectness;
  std::vector<std::pair<int, float>> classes;
};

// The candidates of the fixtures (make_yolo_fixture.py: CANDIDATES). For a 1280 x 720 frame the
// letterbox is scale 0.5, 140 grey rows above and below: frame = ((x, y) - (0, 140)) / 0.5.
const std::vector<RawCandidate> kCandidates = {
    {200, 300, 100, 80, 1.0f, {{kCar, 0.9f}, {kTrain, 0.1f}}},  // frame (300, 240, 500, 400)
    {210, 300, 100, 80, 1.0f, {{kCar, 0.8f}}},                   // IoU 0.82 with the car above
    {200, 300, 100, 80, 1.0f, {{kTruck, 0.7f}}},                 // the first car's box, a truck
    {400, 400, 50, 50, 1.0f, {{kDog, 0.95f}, {kCar, 0.3f}}},     // a dog: not a road user
    {600, 300, 20, 60, 1.0f, {{kPerson, 0.2f}}},                 // below 0.25
    {500, 320, 40, 120, 0.5f, {{kPerson, 0.8f}}},                // yolov5 score 0.5 x 0.8
    {10, 320, 40, 40, 1.0f, {{kBicycle, 0.5f}}},                 // x1 = -20 in the frame: clipped to 0
    {300, 50, 60, 40, 1.0f, {{kBus, 0.85f}}},                    // in the top padding only
    {100, 490, 40, 40, 1.0f, {{kMotorcycle, 0.6f}}},             // y2 = 740 > 720: clipped
    {600, 200, 30, 20, 1.0f, {{kCar, 0.3f}}},                    // far car
};

// out: [1, N, 85] (yolov5) or [1, 84, N] (yolov8; class score = objectness x class).
cv::Mat raw_tensor(const std::vector<RawCandidate>& candidates, Layout layout) {
  const int n = static_cast<int>(candidates.size());
  const bool v5 = layout == Layout::kYolov5;
  const int sizes[] = {1, v5 ? n : 84, v5 ? 85 : n};
  cv::Mat out(3, sizes, CV_32F, cv::Scalar(0));
  float* data = out.ptr<float>();
  const auto set = [&](int i, int k, float value) { data[v5 ? i * 85 + k : k * n + i] = value; };
  for (int i = 0; i < n; ++i) {
    const RawCandidate& c = candidates[static_cast<size_t>(i)];
    set(i, 0, c.cx), set(i, 1, c.cy), set(i, 2, c.w), set(i, 3, c.h);
    if (v5) set(i, 4, c.objectness);
    for (const auto& [id, score] : c.classes) set(i, (v5 ? 5 : 4) + id, v5 ? score : c.objectness * score);
  }
  return out;
}

struct Expected {
  std::string type;
  float score, x1, y1, x2, y2;
};

// The fixtures' detections on a 1280 x 720 frame with the default config, best first.
const std::vector<Expected> kExpected = {
    {"car", 0.9f, 300, 240, 500, 400},        {"truck", 0.7f, 300, 240, 500, 400},
    {"motorcycle", 0.6f, 160, 660, 240, 720}, {"bicycle", 0.5f, 0, 320, 60, 400},
    {"person", 0.4f, 960, 240, 1040, 480},    {"car", 0.3f, 1170, 100, 1230, 140},
};

void expect_detections(const std::vector<data::Detection>& got, const std::vector<Expected>& want, int frame) {
  ASSERT_EQ(got.size(), want.size());
  for (size_t i = 0; i < want.size(); ++i) {
    SCOPED_TRACE("detection " + std::to_string(i) + " (" + want[i].type + ")");
    EXPECT_EQ(got[i].frame, frame);
    EXPECT_EQ(got[i].type, want[i].type);
    EXPECT_FLOAT_EQ(static_cast<float>(got[i].score), want[i].score);
    EXPECT_EQ(got[i].box.x1, want[i].x1);
    EXPECT_EQ(got[i].box.y1, want[i].y1);
    EXPECT_EQ(got[i].box.x2, want[i].x2);
    EXPECT_EQ(got[i].box.y2, want[i].y2);
  }
}

Letterbox hd_letterbox() {
  Letterbox lb;
  letterbox(cv::Mat(720, 1280, CV_8UC3, cv::Scalar(10, 20, 30)), 640, &lb);
  return lb;
}

std::string error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const Error& e) {
    return e.what();
  }
  return "(no toi::Error)";
}

// ---- letterbox --------------------------------------------------------------------------------

TEST(Letterbox, WideFramePadsTopAndBottomWithGrey) {
  Letterbox lb;
  const cv::Mat in = letterbox(cv::Mat(720, 1280, CV_8UC3, cv::Scalar(10, 20, 30)), 640, &lb);
  EXPECT_EQ(in.size(), cv::Size(640, 640));
  EXPECT_DOUBLE_EQ(lb.scale, 0.5);
  EXPECT_EQ(lb.pad_x, 0);
  EXPECT_EQ(lb.pad_y, 140);
  EXPECT_EQ(lb.frame_size, cv::Size(1280, 720));
  EXPECT_EQ(in.at<cv::Vec3b>(139, 320), cv::Vec3b(114, 114, 114));
  EXPECT_EQ(in.at<cv::Vec3b>(140, 320), cv::Vec3b(10, 20, 30));
  EXPECT_EQ(in.at<cv::Vec3b>(499, 320), cv::Vec3b(10, 20, 30));
  EXPECT_EQ(in.at<cv::Vec3b>(500, 320), cv::Vec3b(114, 114, 114));
}

TEST(Letterbox, OddPaddingPutsTheExtraRowAtTheBottom) {
  Letterbox lb;  // KITTI: 1242 x 375 -> 640 x 193, 447 grey rows: 223 above, 224 below
  const cv::Mat in = letterbox(cv::Mat(375, 1242, CV_8UC3, cv::Scalar(1, 2, 3)), 640, &lb);
  EXPECT_DOUBLE_EQ(lb.scale, 640.0 / 1242.0);
  EXPECT_EQ(lb.pad_y, 223);
  EXPECT_EQ(in.at<cv::Vec3b>(222, 0), cv::Vec3b(114, 114, 114));
  EXPECT_EQ(in.at<cv::Vec3b>(223, 0), cv::Vec3b(1, 2, 3));
  EXPECT_EQ(in.at<cv::Vec3b>(223 + 192, 0), cv::Vec3b(1, 2, 3));
  EXPECT_EQ(in.at<cv::Vec3b>(223 + 193, 0), cv::Vec3b(114, 114, 114));
}

TEST(Letterbox, TallFramePadsLeftAndRightAndSmallFramesAreEnlarged) {
  Letterbox lb;
  letterbox(cv::Mat(640, 320, CV_8UC3), 640, &lb);
  EXPECT_DOUBLE_EQ(lb.scale, 1.0);
  EXPECT_EQ(lb.pad_x, 160);
  EXPECT_EQ(lb.pad_y, 0);
  letterbox(cv::Mat(160, 320, CV_8UC3), 640, &lb);
  EXPECT_DOUBLE_EQ(lb.scale, 2.0);
  EXPECT_EQ(lb.pad_y, 160);
}

// ---- decoding (pure, over a constructed tensor) -----------------------------------------------

// The fixtures' 10 candidates fit no real export's count (auto refuses them, OutputLayout
// below), so these tests name the layout.
class Decode : public testing::TestWithParam<Layout> {
 protected:
  static DetectConfig config() {
    DetectConfig c;
    c.layout = GetParam() == Layout::kYolov5 ? "yolov5" : "yolov8";
    return c;
  }
};

TEST_P(Decode, KeepsRoadUsersAboveThresholdClipsAndSuppressesWithinEachClass) {
  const auto got = decode_output(raw_tensor(kCandidates, GetParam()), hd_letterbox(), config(), 3, "m.onnx");
  expect_detections(got, kExpected, 3);
}

TEST_P(Decode, ClassAgnosticNmsAlsoSuppressesTheTruckUnderTheCar) {
  DetectConfig config = Decode::config();
  config.class_wise_nms = false;
  std::vector<Expected> want = kExpected;
  want.erase(want.begin() + 1);
  expect_detections(decode_output(raw_tensor(kCandidates, GetParam()), hd_letterbox(), config, 0, "m"), want, 0);
}

TEST_P(Decode, ThresholdClassesAndMaxDetectionsComeFromTheConfig) {
  DetectConfig config = Decode::config();
  config.score_threshold = 0.1;  // the 0.2 person now stays: frame (1180, 260, 1220, 380)
  auto got = decode_output(raw_tensor(kCandidates, GetParam()), hd_letterbox(), config, 0, "m");
  ASSERT_EQ(got.size(), kExpected.size() + 1);
  EXPECT_EQ(got.back().type, "person");
  EXPECT_EQ(got.back().box.x1, 1180);
  EXPECT_EQ(got.back().box.y2, 380);

  config = Decode::config();
  config.max_detections = 2;
  got = decode_output(raw_tensor(kCandidates, GetParam()), hd_letterbox(), config, 0, "m");
  expect_detections(got, {kExpected[0], kExpected[1]}, 0);

  config = Decode::config();
  config.classes = {"truck", "dog"};  // the dog is kept once asked for, the cars are not
  got = decode_output(raw_tensor(kCandidates, GetParam()), hd_letterbox(), config, 0, "m");
  ASSERT_EQ(got.size(), 2u);
  EXPECT_EQ(got[0].type, "dog");
  EXPECT_EQ(got[1].type, "truck");
}

TEST_P(Decode, MapsBackToATallFrame) {
  Letterbox lb;  // 320 x 640 frame: scale 1, 160 grey columns left and right
  letterbox(cv::Mat(640, 320, CV_8UC3), 640, &lb);
  const std::vector<RawCandidate> one = {{300, 100, 40, 20, 1.0f, {{kCar, 0.5f}}},
                                         {100, 100, 40, 20, 1.0f, {{kCar, 0.9f}}}};  // in the padding
  expect_detections(decode_output(raw_tensor(one, GetParam()), lb, config(), 1, "m"),
                    {{"car", 0.5f, 120, 90, 160, 110}}, 1);
}

INSTANTIATE_TEST_SUITE_P(Layouts, Decode, testing::Values(Layout::kYolov5, Layout::kYolov8),
                         [](const auto& info) { return info.param == Layout::kYolov5 ? "yolov5" : "yolov8"; });

// A zero tensor of shape [1, a, b].
cv::Mat zeros3(int a, int b) {
  const int sizes[] = {1, a, b};
  return cv::Mat(3, sizes, CV_32F, cv::Scalar(0));
}

TEST(OutputLayout, AutoTellsTheThreeFamiliesApartByCandidateCountAndRefusesTheRest) {
  EXPECT_EQ(grid_cells(640), 8400);
  EXPECT_EQ(grid_cells(416), 3549);
  EXPECT_EQ(grid_cells(64), 84);
  // At 416: YOLOX has one row per grid cell, YOLOv5 three (anchors), YOLOv8 a column per cell.
  EXPECT_EQ(output_layout(zeros3(3549, 85), "auto", "m", 416), Layout::kYolox);
  EXPECT_EQ(output_layout(zeros3(3 * 3549, 85), "auto", "m", 416), Layout::kYolov5);
  EXPECT_EQ(output_layout(zeros3(84, 3549), "auto", "m", 416), Layout::kYolov8);
  // The YOLOX export read at a wrong input size: its rows fit no count there.
  const std::string wrong_size = error_of([] { output_layout(zeros3(3549, 85), "auto", "x.onnx", 640); });
  EXPECT_NE(wrong_size.find("x.onnx: detector output [1, 3549, 85] has 3549 candidates, which fits no layout at this "
                            "input size (is detect.input_size the export's imgsz?)"),
            std::string::npos)
      << wrong_size;
  EXPECT_NE(wrong_size.find("[1, 25200, 85] (yolov5), [1, 84, 8400] (yolov8) or [1, 8400, 85] (yolox)"),
            std::string::npos)
      << wrong_size;
  // The fixtures' 10 candidates: refused by auto, taken when the layout is named.
  EXPECT_NE(error_of([] { output_layout(raw_tensor(kCandidates, Layout::kYolov5), "auto", "m", 640); })
                .find("has 10 candidates"),
            std::string::npos);
  EXPECT_EQ(output_layout(raw_tensor(kCandidates, Layout::kYolov5), "yolov5", "m", 640), Layout::kYolov5);
  EXPECT_EQ(output_layout(raw_tensor(kCandidates, Layout::kYolov8), "yolov8", "m", 640), Layout::kYolov8);

  const std::string wrong = error_of([] { output_layout(raw_tensor(kCandidates, Layout::kYolov5), "yolov8", "m.onnx", 640); });
  EXPECT_NE(wrong.find("m.onnx: detector output [1, 10, 85] is not the yolov8 layout"), std::string::npos) << wrong;
  // yolox needs one row per cell, as its decoding reads the cell from the row.
  EXPECT_NE(error_of([] { output_layout(zeros3(3548, 85), "yolox", "m", 416); }).find("is not the yolox layout"),
            std::string::npos);

  const int flat[] = {10, 85};
  const std::string two_d = error_of([&] { output_layout(cv::Mat(2, flat, CV_32F), "auto", "m", 640); });
  EXPECT_NE(two_d.find("[10, 85] has no known layout"), std::string::npos) << two_d;
}

// YOLOX rows hold grid offsets: centre = (cell + d) x stride, size = exp(log size) x stride, and
// the score objectness x class. Rows of the 416 grid: 52 x 52 at stride 8 (rows 0-2703), 26 x 26
// at 16 (2704-3379), 13 x 13 at 32 (3380-3548). Exact to the box on a 1242 x 375 frame (scale
// 416 / 1242, top-left placement: no padding offset).
TEST(DecodeYolox, RowsAreDecodedFromTheirGridCell) {
  cv::Mat out = zeros3(3549, 85);
  float* d = out.ptr<float>();
  const auto set = [&](int row, float dx, float dy, float lw, float lh, float obj, int cls, float score) {
    float* r = d + static_cast<size_t>(row) * 85;
    r[0] = dx, r[1] = dy, r[2] = lw, r[3] = lh, r[4] = obj, r[5 + cls] = score;
  };
  // stride 8, cell (x 10, y 5): centre (84, 44), size exp(ln 4) x 8 = 32 by exp(ln 2) x 8 = 16
  set(5 * 52 + 10, 0.5f, 0.5f, std::log(4.f), std::log(2.f), 0.9f, kCar, 0.8f);
  // stride 16, cell (3, 2): centre (56, 40), 16 x 16
  set(2704 + 2 * 26 + 3, 0.5f, 0.5f, 0.f, 0.f, 1.0f, kPerson, 0.5f);
  // stride 32, cell (12, 0): centre (400, 16), 64 x 32; score 0.2 x 0.9 below 0.25
  set(3380 + 12, 0.5f, 0.5f, std::log(2.f), 0.f, 0.2f, kTruck, 0.9f);
  Letterbox lb;
  const cv::Mat input = letterbox(cv::Mat(375, 1242, CV_8UC3, cv::Scalar(1, 2, 3)), 416, &lb, Placement::kTopLeft);
  EXPECT_EQ(lb.pad_x, 0);
  EXPECT_EQ(lb.pad_y, 0);
  EXPECT_EQ(input.at<cv::Vec3b>(124, 0), cv::Vec3b(1, 2, 3));  // int(375 x 416 / 1242) = 125 rows of image
  EXPECT_EQ(input.at<cv::Vec3b>(125, 0), cv::Vec3b(114, 114, 114));
  EXPECT_EQ(input.at<cv::Vec3b>(0, 415), cv::Vec3b(1, 2, 3));
  DetectConfig config;
  config.input_size = 416;
  const auto got = decode_output(out, lb, config, 2, "yolox.onnx");
  const auto px = [&](double v) { return static_cast<float>(v / lb.scale); };  // input -> frame pixels
  expect_detections(got, {{"car", 0.72f, px(68), px(36), px(100), px(52)}, {"person", 0.5f, px(48), px(32), px(64), px(48)}},
                    2);
}
// ---- the ONNX fixtures through OpenCV's DNN module --------------------------------------------

struct Fixture {
  std::string file;
  Layout layout;
};

class OnnxFixture : public testing::TestWithParam<Fixture> {};

TEST_P(OnnxFixture, NetworkOutputsExactlyTheCandidateTable) {
  cv::dnn::Net net = cv::dnn::readNetFromONNX(kFixtures + GetParam().file);
  net.setInput(cv::dnn::blobFromImage(cv::Mat(640, 640, CV_8UC3, cv::Scalar(50, 60, 70)), 1.0 / 255));
  const cv::Mat out = net.forward();
  const cv::Mat want = raw_tensor(kCandidates, GetParam().layout);
  ASSERT_EQ(out.dims, 3);
  for (int d = 0; d < 3; ++d) ASSERT_EQ(out.size[d], want.size[d]) << "dimension " << d;
  EXPECT_EQ(cv::norm(out.reshape(1, 1), want.reshape(1, 1), cv::NORM_INF), 0.0);
}

DetectConfig fixture_config(Layout layout) {
  DetectConfig c;
  c.layout = layout == Layout::kYolov5 ? "yolov5" : "yolov8";  // 10 candidates: auto refuses them
  return c;
}

TEST_P(OnnxFixture, DetectsOnANonSquareFrame) {
  OnnxDetector detector(kFixtures + GetParam().file, fixture_config(GetParam().layout));
  EXPECT_EQ(detector.layout(), GetParam().layout);
  const cv::Mat frame(720, 1280, CV_8UC3, cv::Scalar(90, 120, 150));
  expect_detections(detector.detect(frame, 7), kExpected, 7);
  expect_detections(detector.detect(frame, 8, PixelOrder::kRgb), kExpected, 8);
}

TEST_P(OnnxFixture, AForcedLayoutThatDoesNotFitIsAnError) {
  DetectConfig config;
  config.layout = GetParam().layout == Layout::kYolov5 ? "yolov8" : "yolov5";
  const std::string what = error_of([&] { OnnxDetector(kFixtures + GetParam().file, config); });  // at load
  EXPECT_NE(what.find(GetParam().file + ": detector output"), std::string::npos) << what;
  EXPECT_NE(what.find("is not the " + config.layout + " layout"), std::string::npos) << what;
}

INSTANTIATE_TEST_SUITE_P(Layouts, OnnxFixture,
                         testing::Values(Fixture{"yolov5_tiny.onnx", Layout::kYolov5},
                                         Fixture{"yolov8_tiny.onnx", Layout::kYolov8}),
                         [](const auto& info) { return info.param.layout == Layout::kYolov5 ? "yolov5" : "yolov8"; });

TEST(OnnxDetector, OutputOfNoLayoutNamesTheModelAndTheShapeAtLoad) {
  const std::string what = error_of([&] { OnnxDetector(kFixtures + "bad_layout.onnx", DetectConfig{}); });
  EXPECT_NE(what.find("bad_layout.onnx: detector output [1, 6, 7] has no known layout; expected [1, 25200, 85] "
                      "(yolov5), [1, 84, 8400] (yolov8) or [1, 8400, 85] (yolox) at detect.input_size 640"),
            std::string::npos)
      << what;
}

TEST(OnnxDetector, MissingOrUnreadableModelFileIsAClearError) {
  const std::string missing = error_of([] { OnnxDetector("/nonexistent/yolo.onnx", DetectConfig{}); });
  EXPECT_NE(missing.find("/nonexistent/yolo.onnx: detector model not found"), std::string::npos) << missing;

  test::TempDir dir;
  std::ofstream(dir / "garbage.onnx") << "this is not a protobuf";
  const std::string garbage = error_of([&] { OnnxDetector(dir / "garbage.onnx", DetectConfig{}); });
  EXPECT_NE(garbage.find("garbage.onnx: OpenCV's DNN module cannot load this ONNX model"), std::string::npos)
      << garbage;
}

TEST(OnnxDetector, RefusesConfigsOutOfRange) {
  const std::string model = kFixtures + "yolov8_tiny.onnx";
  DetectConfig config;
  config.classes = {"car", "lorry"};
  EXPECT_NE(error_of([&] { OnnxDetector(model, config); }).find("'lorry' is not a COCO class"), std::string::npos);
  config = DetectConfig{};
  config.input_size = 100;
  EXPECT_NE(error_of([&] { OnnxDetector(model, config); }).find("multiple of 32"), std::string::npos);
  config = DetectConfig{};
  config.nms_iou = 1.5;
  EXPECT_NE(error_of([&] { OnnxDetector(model, config); }).find("detect.nms_iou"), std::string::npos);
}

// ---- the config section and the fixture generator ---------------------------------------------

TEST(DetectConfig, KeysAreSettableAndChoicesChecked) {
  ExperimentConfig config;
  apply_override(config, "detect.score_threshold=0.4");
  apply_override(config, "detect.layout=yolov8");
  EXPECT_DOUBLE_EQ(config.detect.score_threshold, 0.4);
  EXPECT_EQ(config.detect.layout, "yolov8");
  apply_override(config, "detect.layout=yolox");
  EXPECT_EQ(config.detect.layout, "yolox");
  EXPECT_THROW(apply_override(config, "detect.layout=yolov7"), Error);
  EXPECT_EQ(config.detect.classes, DetectConfig{}.classes);
  apply_override(config, "detect.classes=car,truck");
  EXPECT_EQ(config.detect.classes, (std::vector<std::string>{"car", "truck"}));
}

TEST(FixtureScript, StillReproducesTheCommittedFixtures) {
  if (std::system("/usr/bin/python3 -c 'import onnx, numpy' >/dev/null 2>&1") != 0)
    GTEST_SKIP() << "/usr/bin/python3 with onnx and numpy (python3-onnx) is not installed";
  const std::string command = "/usr/bin/python3 " + std::string(TOI_SOURCE_DIR) +
                              "/tests/detect/make_yolo_fixture.py --check " + kFixtures;
  EXPECT_EQ(std::system(command.c_str()), 0) << command;
}

}  // namespace
}  // namespace toi::detect
