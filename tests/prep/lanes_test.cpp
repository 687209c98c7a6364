#include <gtest/gtest.h>

#include <algorithm>
#include <numeric>
#include <random>

#include <opencv2/imgproc.hpp>

#include "core/error.h"
#include "data/parsers.h"
#include "prep/lane_eval.h"
#include "prep/lanes.h"
#include "synth/generate.h"
#include "test_util.h"

namespace toi::prep {
namespace {

float px(const FrameLanes& l, int lane, int row) { return l.points[(lane * kLaneRows + row) * 2]; }
float py(const FrameLanes& l, int lane, int row) { return l.points[(lane * kLaneRows + row) * 2 + 1]; }

TEST(LaneRows, EvenlySpacedBottomToTop) {
  LaneConfig config;
  const auto rows = lane_rows(config);
  EXPECT_FLOAT_EQ(rows[0], 1.0f);
  EXPECT_FLOAT_EQ(rows[9], 0.55f);
  EXPECT_NEAR(rows[1] - rows[0], -0.05f, 1e-6);
}

TEST(ResampleLanes, OrdersByBottomXInterpolatesAndZeroesMissing) {
  LaneConfig config;
  // Right lane given first; both straight from the bottom to y = 0.5.
  const Polyline right = {{0.8f, 1.0f}, {0.6f, 0.5f}};
  const Polyline left = {{0.4f, 0.5f}, {0.2f, 1.0f}};  // unsorted on purpose
  const FrameLanes l = resample_lanes({right, left}, config);
  ASSERT_EQ(l.num_lanes(), 2);
  EXPECT_TRUE(l.valid[0] && l.valid[1] && !l.valid[2] && !l.valid[3]);
  EXPECT_FLOAT_EQ(px(l, 0, 0), 0.2f);  // left lane first
  EXPECT_FLOAT_EQ(px(l, 1, 0), 0.8f);
  EXPECT_FLOAT_EQ(py(l, 0, 9), 0.55f);
  EXPECT_NEAR(px(l, 0, 9), 0.2f + 0.2f * 0.45f / 0.5f, 1e-5);  // linear along the lane
  for (int i = 2 * kLaneRows * 2; i < kLaneValues; ++i) EXPECT_EQ(l.points[i], 0.0f);
  ASSERT_EQ(l.polylines.size(), 2u);
  EXPECT_FLOAT_EQ(l.polylines[0].front().y, 1.0f);  // bottom to top
}

TEST(ResampleLanes, ExtrapolatesShortLanesAndClamps) {
  LaneConfig config;
  const Polyline short_lane = {{0.5f, 0.8f}, {0.6f, 0.7f}};  // dx/dy = -1
  const FrameLanes l = resample_lanes({short_lane}, config);
  ASSERT_TRUE(l.valid[0]);
  EXPECT_NEAR(px(l, 0, 0), 0.3f, 1e-5);   // extrapolated to y = 1
  const Polyline steep = {{0.1f, 0.9f}, {0.3f, 0.8f}};  // x < 0 at the bottom -> clamped
  EXPECT_EQ(px(resample_lanes({steep}, config), 0, 0), 0.0f);
}

TEST(ResampleLanes, KeepsTheFourNearestTheCentreAndDropsOnePointLanes) {
  LaneConfig config;
  std::vector<Polyline> lanes;
  for (float x : {0.02f, 0.2f, 0.4f, 0.6f, 0.8f, 0.99f})
    lanes.push_back({{x, 1.0f}, {x, 0.5f}});
  lanes.push_back({{0.5f, 0.9f}});  // one point: cannot be resampled, dropped
  const FrameLanes l = resample_lanes(lanes, config);
  ASSERT_EQ(l.num_lanes(), 4);
  EXPECT_FLOAT_EQ(px(l, 0, 0), 0.2f);
  EXPECT_FLOAT_EQ(px(l, 3, 0), 0.8f);
}

// CULane lines as CLRNet writes them: `x y` pairs, 5 decimals, from the bottom row of a
// 1640 x 590 frame upwards in steps of 20 px.
constexpr const char* kClrnetLines =
    "523.77778 589.00000 541.34722 569.00000 558.91667 549.00000 576.48611 529.00000 594.05556 509.00000 \n"
    "1190.25000 589.00000 1165.50000 569.00000 1140.75000 549.00000 1116.00000 529.00000 \n";

TEST(CulaneImport, ReadsClrnetOutputIntoTheFixedTensor) {
  LaneConfig config;
  const auto lanes = data::parse_culane_lines(kClrnetLines, "00000.lines.txt");
  ASSERT_EQ(lanes.size(), 2u);
  const FrameLanes l = lanes_from_culane(lanes, 1640, 590, config);
  ASSERT_EQ(l.num_lanes(), 2);
  // Bottom row y = 590/590 = 1: extrapolated one pixel below the first point (y = 589).
  EXPECT_NEAR(px(l, 0, 0) * 1640, 523.77778 - (541.34722 - 523.77778) / 20.0, 0.05);
  EXPECT_NEAR(px(l, 1, 0) * 1640, 1190.25 + 24.75 / 20.0, 0.05);
  EXPECT_NEAR(l.polylines[0][0].x * 1640, 523.77778, 1e-2);
}

TEST(CulaneImport, MalformedFilesAreClearErrors) {
  // A lane with one point.
  try {
    data::parse_culane_lines("523.0 589.0\n", "DIR/0001/0000000003.lines.txt");
    FAIL() << "one-point lane accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("0000000003.lines.txt"), std::string::npos) << e.what();
  }
  // Odd number of values, junk.
  EXPECT_THROW(data::parse_culane_lines("1 2 3\n", "x.lines.txt"), Error);
  EXPECT_THROW(data::parse_culane_lines("1 2 abc 4\n", "x.lines.txt"), Error);
  // An empty file: a frame without lanes.
  EXPECT_TRUE(data::parse_culane_lines("", "x.lines.txt").empty());
}

TEST(Hungarian, HandComputedSquareAndRectangular) {
  // Classic 3x3: optimum 0->1, 1->0, 2->2 with cost 2 + 2 + 2... written out:
  const std::vector<std::vector<double>> cost = {{4, 1, 3}, {2, 0, 5}, {3, 2, 2}};
  // Assignments and costs: (0,1)+(1,0)+(2,2) = 1+2+2 = 5 is the minimum.
  EXPECT_EQ(hungarian(cost), (std::vector<int>{1, 0, 2}));
  // 2 rows, 3 columns.
  EXPECT_EQ(hungarian({{5, 1, 9}, {1, 8, 9}}), (std::vector<int>{1, 0}));
  // 3 rows, 2 columns: one row stays unassigned (-1).
  const auto a = hungarian({{1, 9}, {9, 1}, {5, 5}});
  EXPECT_EQ(a[0], 0);
  EXPECT_EQ(a[1], 1);
  EXPECT_EQ(a[2], -1);
  EXPECT_TRUE(hungarian({}).empty());
}

TEST(Hungarian, MatchesBruteForceOnRandomMatrices) {
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(0, 10);
  for (int trial = 0; trial < 40; ++trial) {
    const int n = 1 + trial % 6;
    std::vector<std::vector<double>> cost(n, std::vector<double>(n));
    for (auto& r : cost)
      for (auto& c : r) c = u(rng);
    std::vector<int> perm(n);
    std::iota(perm.begin(), perm.end(), 0);
    double best = 1e18;
    do {
      double s = 0;
      for (int i = 0; i < n; ++i) s += cost[i][perm[i]];
      best = std::min(best, s);
    } while (std::next_permutation(perm.begin(), perm.end()));
    const auto a = hungarian(cost);
    double got = 0;
    for (int i = 0; i < n; ++i) got += cost[i][a[i]];
    EXPECT_NEAR(got, best, 1e-9) << "n=" << n;
  }
}

TEST(MatchLanes, CulaneStyleIouMatching) {
  const Polyline a = {{100, 370}, {300, 200}}, b = {{900, 370}, {700, 200}};
  const Polyline a_near = {{104, 370}, {304, 200}};   // 4 px off: IoU well above 0.5
  const Polyline a_far = {{160, 370}, {360, 200}};    // 60 px off at 30 px width: no overlap
  LaneMatch m = match_lanes({a_near, b}, {a, b}, 1242, 375);
  EXPECT_EQ(m.true_positives, 2);
  EXPECT_EQ(m.false_positives, 0);
  m = match_lanes({a_far}, {a, b}, 1242, 375);
  EXPECT_EQ(m.true_positives, 0);
  EXPECT_EQ(m.false_positives, 1);
  EXPECT_EQ(m.false_negatives, 2);
  EXPECT_NEAR(lane_f1({2, 0, 0}), 1.0, 1e-12);
  EXPECT_NEAR(lane_f1({1, 1, 1}), 0.5, 1e-12);
  EXPECT_NEAR(lane_f1({0, 0, 0}), 1.0, 1e-12);  // nothing to find, nothing found
}

// A road picture: grey asphalt, dark sky, white markings converging to a vanishing point.
cv::Mat road_image(int w, int h, double curve, const std::vector<double>& bottom_xs,
                   std::vector<Polyline>* truth) {
  cv::Mat img(h, w, CV_8UC3, cv::Scalar(90, 90, 95));
  img(cv::Rect(0, 0, w, h / 2)).setTo(cv::Scalar(120, 160, 210));
  const double vx = 0.5 * w, vy = 0.45 * h;
  for (double bx : bottom_xs) {
    Polyline lane;
    for (int k = 0; k <= 20; ++k) {
      const double y = h - 1 - k * (h - 1 - (vy + 0.08 * h)) / 20.0;
      const double t = (h - 1 - y) / (h - 1 - vy);
      const double x = bx + (vx - bx) * t + curve * w * t * t;
      lane.emplace_back(float(x), float(y));
    }
    std::vector<cv::Point> pts;
    for (auto& p : lane) pts.emplace_back(int(p.x), int(p.y));
    cv::polylines(img, pts, false, cv::Scalar(235, 235, 235), std::max(2, w / 120), cv::LINE_AA);
    truth->push_back(lane);
  }
  return img;
}

TEST(LaneDetector, FindsStraightAndGentlyCurvedLanes) {
  LaneConfig config;
  LaneMatch total;
  for (double curve : {0.0, 0.05, -0.05}) {
    LaneDetector detector(config);
    std::vector<Polyline> truth;
    const cv::Mat img = road_image(1242, 375, curve, {150, 500, 760, 1100}, &truth);
    FrameLanes found;
    for (int k = 0; k < 3; ++k) found = detector.detect(img);
    std::vector<Polyline> predicted;
    for (auto lane : found.polylines) {
      for (auto& p : lane) p = {p.x * 1242, p.y * 375};
      predicted.push_back(lane);
    }
    const LaneMatch m = match_lanes(predicted, truth, 1242, 375);
    total.true_positives += m.true_positives;
    total.false_positives += m.false_positives;
    total.false_negatives += m.false_negatives;
  }
  EXPECT_GE(lane_f1(total), 0.8) << "tp " << total.true_positives << " fp " << total.false_positives
                                 << " fn " << total.false_negatives;
}

TEST(LaneDetector, EmptyRoadHasNoLanes) {
  LaneConfig config;
  LaneDetector detector(config);
  cv::Mat img(375, 1242, CV_8UC3, cv::Scalar(90, 90, 95));
  const FrameLanes l = detector.detect(img);
  EXPECT_EQ(l.num_lanes(), 0);
  for (float v : l.points) EXPECT_EQ(v, 0.0f);
}

TEST(OpenRoad, NotTurningAndEveryTrueLaneFromTheBottomToFarAhead) {
  // 1242 x 375 frame: far_row 0.52 -> the lanes must reach y <= 195.
  const Polyline left = {{300, 370}, {560, 190}}, right = {{1000, 370}, {660, 190}};
  EXPECT_TRUE(is_open_road({left, right}, 0.5, 1242, 375));
  EXPECT_FALSE(is_open_road({left, right}, 3.0, 1242, 375));   // turning: |wu| > 2.2 deg/s
  EXPECT_FALSE(is_open_road({left, right}, -3.0, 1242, 375));
  const Polyline stops = {{1000, 370}, {700, 230}};             // paint ends at an intersection
  EXPECT_FALSE(is_open_road({left, stops}, 0.0, 1242, 375));
  const Polyline starts_late = {{900, 300}, {660, 190}};         // intersection just behind
  EXPECT_FALSE(is_open_road({left, starts_late}, 0.0, 1242, 375));
  const Polyline from_side = {{1235, 300}, {660, 190}};          // leaves the frame at its side
  EXPECT_TRUE(is_open_road({left, from_side}, 0.0, 1242, 375));
  EXPECT_FALSE(is_open_road({}, 0.0, 1242, 375));                // no lanes: nothing to judge
}

TEST(LanePrecisionRecall, HandComputed) {
  EXPECT_NEAR(lane_precision({3, 1, 2}), 0.75, 1e-12);
  EXPECT_NEAR(lane_recall({3, 1, 2}), 0.6, 1e-12);
  EXPECT_NEAR(lane_precision({0, 0, 2}), 1.0, 1e-12);  // nothing predicted
  LaneMatch total{1, 2, 3};
  add_match(total, {4, 5, 6});
  EXPECT_EQ(total.true_positives, 5);
  EXPECT_EQ(total.false_positives, 7);
  EXPECT_EQ(total.false_negatives, 9);
}

// Issue 4 acceptance: F1 >= 0.8 on the open-road frames of a `toi synth` set against its true
// lanes. The detector was developed on seed 1 and checked on seed 2; this set uses seed 3, with
// parked cars only (the static world - markings, curbs, crosswalks - is what the lanes see, and
// it keeps the test near 20 s: 200 frames rendered, about 20 of them open road).
TEST(LaneDetector, F1OnOpenRoadOfASynthSet) {
  test::TempDir dir;
  synth::SynthConfig config;
  config.drives = 2;
  config.frames = 100;
  config.seed = 3;
  config.scenarios = {"parked"};
  config.semantic = false;
  config.png_compression = 0;
  synth::GenerateOptions options;
  options.progress = false;
  synth::generate(config, dir.str(), options);
  const LaneEvaluation e = evaluate_lane_detector(dir.str(), LaneConfig{});
  const LaneMatch& m = e.open_road;
  const std::string counts = "tp " + std::to_string(m.true_positives) + " fp " + std::to_string(m.false_positives) +
                             " fn " + std::to_string(m.false_negatives) + " over " +
                             std::to_string(e.open_road_frames) + " open-road frames of " + std::to_string(e.frames);
  EXPECT_EQ(e.frames, 200);
  ASSERT_GE(e.open_road_frames, 15) << counts;  // enough open road for the figure to mean something
  EXPECT_GE(lane_f1(m), 0.8) << counts;
  EXPECT_GE(lane_precision(m), 0.7) << counts;
  EXPECT_GE(lane_recall(m), 0.7) << counts;
  RecordProperty("lane_f1_open_road", std::to_string(lane_f1(m)));
  RecordProperty("lane_f1_all", std::to_string(lane_f1(e.all)));
}

}  // namespace
}  // namespace toi::prep
