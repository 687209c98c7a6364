#include <gtest/gtest.h>

#include <opencv2/imgcodecs.hpp>

#include "core/error.h"
#include "core/fs.h"
#include "prep/semantic.h"
#include "test_util.h"

namespace toi::prep {
namespace {

TEST(CityscapesPalette, ColoursTrainIdsAndIgnore) {
  cv::Mat ids(1, 4, CV_8UC1);
  ids.at<uchar>(0, 0) = 0;    // road
  ids.at<uchar>(0, 1) = 13;   // car
  ids.at<uchar>(0, 2) = 18;   // bicycle
  ids.at<uchar>(0, 3) = 255;  // ignore
  const cv::Mat c = colour_labels(ids, "x.png");
  EXPECT_EQ(c.at<cv::Vec3b>(0, 0), cv::Vec3b(128, 64, 128));
  EXPECT_EQ(c.at<cv::Vec3b>(0, 1), cv::Vec3b(0, 0, 142));
  EXPECT_EQ(c.at<cv::Vec3b>(0, 2), cv::Vec3b(119, 11, 32));
  EXPECT_EQ(c.at<cv::Vec3b>(0, 3), cv::Vec3b(0, 0, 0));
}

TEST(CityscapesPalette, UnknownClassIdNamesFileAndValue) {
  cv::Mat ids(2, 3, CV_8UC1, cv::Scalar(1));
  ids.at<uchar>(1, 2) = 19;
  try {
    colour_labels(ids, "labels/0001/0000000007.png");
    FAIL() << "class 19 accepted";
  } catch (const Error& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("0000000007.png"), std::string::npos) << what;
    EXPECT_NE(what.find("19"), std::string::npos) << what;
  }
}

TEST(LabelPng, WrongSizeIsResizedNearestOrAnError) {
  test::TempDir dir;
  cv::Mat ids(10, 20, CV_8UC1, cv::Scalar(0));
  ids(cv::Rect(10, 0, 10, 10)).setTo(11);
  cv::imwrite(dir / "a.png", ids);
  PrepConfig config;
  bool resized = false;
  const cv::Mat same = read_label_png(dir / "a.png", 20, 10, config, &resized);
  EXPECT_FALSE(resized);
  const cv::Mat big = read_label_png(dir / "a.png", 40, 20, config, &resized);
  EXPECT_TRUE(resized);
  ASSERT_EQ(big.size(), cv::Size(40, 20));
  EXPECT_EQ(big.at<uchar>(5, 5), 0);
  EXPECT_EQ(big.at<uchar>(5, 35), 11);  // nearest: no blended ids
  config.semantic_size_mismatch = "error";
  try {
    read_label_png(dir / "a.png", 40, 20, config);
    FAIL() << "wrong size accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("20x10"), std::string::npos) << e.what();
  }
}

TEST(LabelPng, MissingCorruptAndColourFilesAreErrors) {
  test::TempDir dir;
  PrepConfig config;
  try {
    read_label_png(dir / "0000000004.png", 0, 0, config);
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("0000000004.png"), std::string::npos);
  }
  atomic_write(dir / "junk.png", "not a png");
  EXPECT_THROW(read_label_png(dir / "junk.png", 0, 0, config), Error);
  cv::Mat colour(4, 4, CV_8UC3, cv::Scalar(128, 64, 128));
  cv::imwrite(dir / "colour.png", colour);
  EXPECT_THROW(read_label_png(dir / "colour.png", 0, 0, config), Error);
}

}  // namespace
}  // namespace toi::prep
