// Bottom-up saliency per box (the Table 2 saliency row): a salient blob scores above plain
// background with both OpenCV methods; boxes outside the frame score 0.
#include <gtest/gtest.h>

#include <opencv2/imgproc.hpp>

#include "core/error.h"
#include "prep/saliency.h"

namespace toi::prep {
namespace {

cv::Mat scene() {
  cv::Mat image(120, 200, CV_8UC3, cv::Scalar(90, 90, 90));
  cv::rectangle(image, cv::Rect(140, 40, 20, 20), cv::Scalar(255, 30, 30), cv::FILLED);
  return image;
}

TEST(Saliency, BlobScoresAboveBackgroundWithBothMethods) {
  for (const char* method : {"spectral", "fine_grained"}) {
    const cv::Mat map = saliency_map(scene(), method);
    ASSERT_EQ(map.type(), CV_32F);
    ASSERT_EQ(map.size(), cv::Size(200, 120));
    const auto s = mean_in_boxes(map, {{138, 38, 162, 62}, {10, 40, 34, 64}, {300, 10, 320, 20}});
    EXPECT_GT(s[0], s[1]) << method;
    EXPECT_EQ(s[2], 0.0) << method;
    EXPECT_GE(s[1], 0.0);
    EXPECT_LE(s[0], 1.0);
  }
}

TEST(Saliency, UnknownMethodIsAnError) { EXPECT_THROW(saliency_map(scene(), "menet"), Error); }

}  // namespace
}  // namespace toi::prep
