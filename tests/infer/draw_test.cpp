// The annotated frames and the MP4: colours where the paper puts them, a real video that
// OpenCV reads back with the expected frame count.
#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

#include <filesystem>

#include "core/error.h"
#include "infer/draw.h"
#include "test_util.h"

namespace toi::infer {
namespace {

FrameResult two_objects() {
  FrameResult f;
  f.frame = 3;
  f.intention = 1;
  f.objects.push_back({1, {20, 100, 80, 160}, 0.9f, true, 0.7f, 0.001f, -1, "closing", {}});   // important, penalised
  f.objects.push_back({2, {200, 100, 260, 160}, 0.1f, false, 0.2f, 1.0f, -1, "", {}});  // unimportant, kept
  return f;
}

TEST(Draw, BoxesRedGreenAndGateBlueYellow) {
  const cv::Mat grey(240, 320, CV_8UC3, cv::Scalar(128, 128, 128));
  InferConfig config;
  const cv::Mat out = draw_frame(grey, two_objects(), {}, config);
  ASSERT_EQ(out.size(), grey.size());
  // Box edges: red (important) and green (unimportant), BGR.
  EXPECT_EQ(out.at<cv::Vec3b>(130, 20), cv::Vec3b(0, 0, 255));
  EXPECT_EQ(out.at<cv::Vec3b>(130, 200), cv::Vec3b(0, 160, 0));
  // Inside: blue tint for the penalised object, yellow tint for the kept one.
  const cv::Vec3b in1 = out.at<cv::Vec3b>(140, 60), in2 = out.at<cv::Vec3b>(140, 240);
  EXPECT_GT(in1[0], in1[2] + 50);  // more blue than red
  EXPECT_GT(in2[2], in2[0] + 50);  // yellow: red and green over blue
  EXPECT_GT(in2[1], in2[0] + 20);
  // Background untouched, input untouched.
  EXPECT_EQ(out.at<cv::Vec3b>(230, 160), cv::Vec3b(128, 128, 128));
  EXPECT_EQ(grey.at<cv::Vec3b>(130, 20), cv::Vec3b(128, 128, 128));

  config.draw_gate = false;
  const cv::Mat no_gate = draw_frame(grey, two_objects(), {}, config);
  EXPECT_EQ(no_gate.at<cv::Vec3b>(140, 60), cv::Vec3b(128, 128, 128));
}

// Prediction = box colour, ground truth = corner tag: a miss shows as a green box with a red tag.
TEST(Draw, GroundTruthCornerTagAndLegend) {
  const cv::Mat grey(240, 320, CV_8UC3, cv::Scalar(128, 128, 128));
  InferConfig config;
  config.draw_gate = false;
  FrameResult f = two_objects();
  EXPECT_EQ(draw_frame(grey, f, {}, config).at<cv::Vec3b>(58 - 4, 12), cv::Vec3b(128, 128, 128));  // no truth line
  f.objects[0].label = 1;  // hit: red box, red tag
  f.objects[1].label = 1;  // miss: green box, red tag
  const cv::Mat out = draw_frame(grey, f, {}, config);
  EXPECT_EQ(out.at<cv::Vec3b>(103, 23), cv::Vec3b(0, 0, 255));   // tag inside object 1's corner
  EXPECT_EQ(out.at<cv::Vec3b>(103, 203), cv::Vec3b(0, 0, 255));  // tag of the missed object 2
  EXPECT_EQ(out.at<cv::Vec3b>(130, 200), cv::Vec3b(0, 160, 0));  // its box stays the prediction's colour
  EXPECT_EQ(out.at<cv::Vec3b>(140, 240), cv::Vec3b(128, 128, 128));  // inside: untouched
  // Legend swatches: predicted important (red) on the first line, truth on the second.
  EXPECT_EQ(out.at<cv::Vec3b>(36, 12), cv::Vec3b(0, 0, 255));
  EXPECT_EQ(out.at<cv::Vec3b>(54, 12), cv::Vec3b(0, 0, 255));
}

TEST(Draw, LanesAreDrawn) {
  const cv::Mat black(240, 320, CV_8UC3, cv::Scalar(0, 0, 0));
  data::Lane lane;
  lane.points = {{100, 239}, {150, 130}};
  InferConfig config;
  const cv::Mat out = draw_frame(black, FrameResult{}, {lane}, config);
  EXPECT_EQ(out.at<cv::Vec3b>(239, 100), cv::Vec3b(255, 255, 0));
  config.draw_lanes = false;
  EXPECT_EQ(draw_frame(black, FrameResult{}, {lane}, config).at<cv::Vec3b>(239, 100), cv::Vec3b(0, 0, 0));
}

TEST(Video, Mp4ReadsBackWithEveryFrame) {
  test::TempDir tmp;
  const std::string path = tmp / "out/v.mp4";
  {
    VideoSink sink(path, 10);
    for (int i = 0; i < 7; ++i) {
      cv::Mat img(120, 160, CV_8UC3, cv::Scalar(i * 30, 40, 200));
      sink.write(draw_frame(img, two_objects(), {}, InferConfig{}));
    }
    EXPECT_FALSE(std::filesystem::exists(path)) << "visible only once complete";
    sink.close();
    EXPECT_EQ(sink.frames_written(), 7);
  }
  ASSERT_TRUE(std::filesystem::exists(path));
  EXPECT_FALSE(std::filesystem::exists(path + ".tmp.mp4"));
  EXPECT_EQ(count_video_frames(path), 7);
}

TEST(Video, AbandonedVideoLeavesNoFile) {
  test::TempDir tmp;
  {
    VideoSink sink(tmp / "v.mp4", 10);
    sink.write(cv::Mat(64, 64, CV_8UC3, cv::Scalar(1, 2, 3)));
  }
  EXPECT_FALSE(std::filesystem::exists(tmp / "v.mp4"));
  EXPECT_FALSE(std::filesystem::exists(tmp / "v.mp4.tmp.mp4"));
}

TEST(Video, EmptyVideoAndUnreadableVideoAreErrors) {
  test::TempDir tmp;
  VideoSink sink(tmp / "v.mp4", 10);
  EXPECT_THROW(sink.close(), Error);
  EXPECT_THROW(count_video_frames(tmp / "none.mp4"), Error);
}

}  // namespace
}  // namespace toi::infer
