#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "core/error.h"
#include "core/fs.h"
#include "core/text.h"
#include "prep/flow.h"
#include "prep_fixture.h"
#include "test_util.h"

namespace toi::prep {
namespace {

TEST(FlowEncoding, HueIsDirectionValueIsClippedMagnitude) {
  cv::Mat flow(1, 4, CV_32FC2);
  flow.at<cv::Vec2f>(0, 0) = {10, 0};   // right, half of max
  flow.at<cv::Vec2f>(0, 1) = {0, 40};   // down, above max -> full value
  flow.at<cv::Vec2f>(0, 2) = {-5, 0};   // left
  flow.at<cv::Vec2f>(0, 3) = {0, 0};    // none -> black
  const cv::Mat rgb = encode_flow(flow, 20.0);
  ASSERT_EQ(rgb.type(), CV_8UC3);
  cv::Mat hsv;
  cv::cvtColor(rgb, hsv, cv::COLOR_RGB2HSV);
  EXPECT_NEAR(hsv.at<cv::Vec3b>(0, 0)[0], 0, 1);     // 0 deg
  EXPECT_NEAR(hsv.at<cv::Vec3b>(0, 0)[2], 128, 1);   // 10 / 20
  EXPECT_NEAR(hsv.at<cv::Vec3b>(0, 1)[0], 45, 1);    // 90 deg / 2
  EXPECT_EQ(hsv.at<cv::Vec3b>(0, 1)[2], 255);
  EXPECT_NEAR(hsv.at<cv::Vec3b>(0, 2)[0], 90, 1);    // 180 deg / 2
  EXPECT_EQ(rgb.at<cv::Vec3b>(0, 3), cv::Vec3b(0, 0, 0));
  // Pure right at full magnitude is red in RGB order.
  cv::Mat right(1, 1, CV_32FC2, cv::Scalar(20, 0));
  EXPECT_EQ(encode_flow(right, 20.0).at<cv::Vec3b>(0, 0), cv::Vec3b(255, 0, 0));
}

// The definition encode_flow keeps: the HSV levels in double, then OpenCV's HSV -> RGB.
cv::Mat encode_flow_in_double(const cv::Mat& flow, double max_magnitude) {
  cv::Mat hsv(flow.size(), CV_8UC3);
  for (int y = 0; y < flow.rows; ++y)
    for (int x = 0; x < flow.cols; ++x) {
      const cv::Vec2f f = flow.at<cv::Vec2f>(y, x);
      const double mag = std::sqrt(double(f[0]) * f[0] + double(f[1]) * f[1]);
      double deg = std::atan2(double(f[1]), double(f[0])) * 180.0 / CV_PI;
      if (deg < 0) deg += 360.0;
      hsv.at<cv::Vec3b>(y, x) = cv::Vec3b(uchar(int(std::lround(deg / 2.0)) % 180), 255,
                                          uchar(std::lround(std::min(mag / max_magnitude, 1.0) * 255.0)));
    }
  cv::Mat rgb;
  cv::cvtColor(hsv, rgb, cv::COLOR_HSV2RGB);
  return rgb;
}

// Every pixel as the double formula gives it: random flows at several scales, directions on the
// hue levels' boundaries (odd degrees) and centres, magnitudes on the value levels' boundaries,
// signed zeros and axis directions.
TEST(FlowEncoding, FloatPathGivesTheLevelsOfTheDoubleFormula) {
  cv::RNG rng(11);
  std::vector<cv::Vec2f> v;
  for (int i = 0; i < 400000; ++i) {
    const double scale = std::pow(10.0, rng.uniform(-3.0, 2.0));
    v.emplace_back(float(rng.gaussian(scale)), float(rng.gaussian(scale)));
  }
  for (int k = 0; k < 3600; ++k) {  // every tenth of a degree, magnitudes on level boundaries
    const double a = k * CV_PI / 1800, m = 20.0 * (k % 256 + 0.5) / 255;
    v.emplace_back(float(m * std::cos(a)), float(m * std::sin(a)));
  }
  for (const float z : {0.0f, -0.0f})
    for (const float w : {0.0f, -0.0f, 3.0f, -3.0f}) v.emplace_back(z, w), v.emplace_back(w, z);
  while (v.size() % 240 != 0) v.emplace_back(float(rng.gaussian(1.0)), float(rng.gaussian(1.0)));
  // One row: 16 pixels a step where the CPU has AVX-512. Rows of 15: the portable loop only.
  const cv::Mat one_row(1, int(v.size()), CV_32FC2, v.data());
  for (const cv::Mat& flow : {one_row, one_row.reshape(2, int(v.size() / 15))})
    for (const double max_magnitude : {20.0, 7.5}) {
      const cv::Mat ours = encode_flow(flow, max_magnitude), theirs = encode_flow_in_double(flow, max_magnitude);
      EXPECT_EQ(cv::countNonZero(cv::Mat(ours != theirs).reshape(1)), 0) << flow.cols << " wide, max " << max_magnitude;
    }
}

TEST(FlowEncoding, DecodeInvertsEncodeUpToQuantisation) {
  cv::Mat flow(8, 8, CV_32FC2);
  for (int y = 0; y < 8; ++y)
    for (int x = 0; x < 8; ++x) {
      const double a = (y * 8 + x) * 2 * CV_PI / 64, m = 2.0 + (x + y) * 1.1;
      flow.at<cv::Vec2f>(y, x) = {float(m * std::cos(a)), float(m * std::sin(a))};
    }
  const cv::Mat back = decode_flow(encode_flow(flow, 20.0), 20.0);
  EXPECT_LT(average_endpoint_error(back, flow), 0.35);
}

TEST(FlowFile, FloRoundTripAndMalformedFiles) {
  test::TempDir dir;
  cv::Mat flow(3, 5, CV_32FC2, cv::Scalar(1.5, -2.25));
  write_flo(dir / "a.flo", flow);
  const cv::Mat back = read_flo(dir / "a.flo");
  ASSERT_EQ(back.size(), flow.size());
  EXPECT_EQ(average_endpoint_error(back, flow), 0.0);
  atomic_write(dir / "bad.flo", "PIEH");
  EXPECT_THROW(read_flo(dir / "bad.flo"), Error);
  std::string bytes = read_file(dir / "a.flo");
  atomic_write(dir / "short.flo", bytes.substr(0, bytes.size() - 4));
  try {
    read_flo(dir / "short.flo");
    FAIL() << "truncated .flo accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("short.flo"), std::string::npos);
  }
}

// Each method recovers a known global shift of a textured image (interior pixels).
class FlowMethods : public testing::TestWithParam<std::string> {};

TEST_P(FlowMethods, RecoverKnownShift) {
  const cv::Mat texture = test::textured_image(120, 120, 7);
  const int dx = 2, dy = 1;
  const cv::Mat prev = texture(cv::Rect(10, 10, 96, 96)).clone();
  const cv::Mat next = texture(cv::Rect(10 - dx, 10 - dy, 96, 96)).clone();  // content moves +dx,+dy
  FlowConfig config;
  config.method = GetParam();
  FlowEstimator estimator(config, 96);
  const cv::Mat flow = estimator.compute(prev, next);
  ASSERT_EQ(flow.type(), CV_32FC2);
  ASSERT_EQ(flow.size(), cv::Size(96, 96));
  const cv::Rect inner(12, 12, 72, 72);
  cv::Mat truth(inner.size(), CV_32FC2, cv::Scalar(dx, dy));
  EXPECT_LT(average_endpoint_error(flow(inner).clone(), truth), 0.3) << GetParam();
}

INSTANTIATE_TEST_SUITE_P(All, FlowMethods, testing::Values("dis", "farneback", "tvl1"));

TEST(FlowEstimator, PushGivesZeroFlowFirstThenMotion) {
  FlowConfig config;
  FlowEstimator estimator(config, 64);
  const cv::Mat texture = test::textured_image(100, 80, 3);
  const cv::Mat a = texture(cv::Rect(10, 10, 80, 60)).clone();
  const cv::Mat b = texture(cv::Rect(6, 10, 80, 60)).clone();
  const cv::Mat first = estimator.push(a);
  ASSERT_EQ(first.size(), cv::Size(64, 64));
  EXPECT_EQ(cv::countNonZero(first.reshape(1)), 0);
  const cv::Mat second = estimator.push(b);
  EXPECT_GT(cv::mean(second)[0] + cv::mean(second)[1] + cv::mean(second)[2], 10.0);
  estimator.reset();
  EXPECT_EQ(cv::countNonZero(estimator.push(b).reshape(1)), 0);
}

TEST(FlowEstimator, RefusesUnknownMethod) {
  FlowConfig config;
  config.method = "lucas";
  EXPECT_THROW(FlowEstimator(config, 64), Error);
}

}  // namespace
}  // namespace toi::prep
