// The TorchScript semantic source, with a tiny model the test writes itself.
#include <gtest/gtest.h>

#include <torch/script.h>

#include "core/error.h"
#include "core/fs.h"
#include "prep/semantic.h"
#include "prep/torchscript_segmenter.h"
#include "test_util.h"
#include "tiny_segmenter.h"

namespace toi::prep {
namespace {

std::string save_module(const std::string& path, const char* source) {
  torch::jit::Module m("TinySegmenter");
  m.define(source);
  m.save(path);
  return path;
}

int expected_class(int red) {
  const double r = (red / 255.0 - 0.485) / 0.229;
  int best = 0;
  for (int k = 1; k < 19; ++k)
    if (std::abs(r - (-2.2 + k * 4.5 / 18)) < std::abs(r - (-2.2 + best * 4.5 / 18))) best = k;
  return best;
}

cv::Mat two_halves() {
  cv::Mat img(8, 12, CV_8UC3, cv::Scalar(0, 50, 50));
  img(cv::Rect(6, 0, 6, 8)).setTo(cv::Scalar(200, 50, 50));
  return img;
}

TEST(TorchscriptSegmenter, RunsASavedModelAndTakesTheArgmax) {
  test::TempDir dir;
  auto seg = make_torchscript_segmenter(save_module(dir / "tiny.pt", test::kTinySegmenter), 1);
  const cv::Mat ids = seg->segment(two_halves());
  ASSERT_EQ(ids.type(), CV_8UC1);
  ASSERT_EQ(ids.size(), cv::Size(12, 8));
  EXPECT_EQ(ids.at<uchar>(3, 2), expected_class(0));
  EXPECT_EQ(ids.at<uchar>(3, 9), expected_class(200));
  EXPECT_NE(expected_class(0), expected_class(200));
  EXPECT_NE(seg->describe().find("tiny.pt"), std::string::npos);
}

TEST(TorchscriptSegmenter, AcceptsTorchvisionStyleDictAndResizesOutput) {
  test::TempDir dir;
  auto seg = make_torchscript_segmenter(save_module(dir / "dict.pt", test::kTinyDictSegmenter), 1);
  const cv::Mat ids = seg->segment(two_halves());
  ASSERT_EQ(ids.size(), cv::Size(12, 8));  // the [1, 19, 4, 6] output is resized to the frame
  EXPECT_EQ(ids.at<uchar>(3, 1), expected_class(0));
  EXPECT_EQ(ids.at<uchar>(3, 10), expected_class(200));
}

TEST(TorchscriptSegmenter, BadFilesAndShapesAreErrors) {
  test::TempDir dir;
  EXPECT_THROW(make_torchscript_segmenter(dir / "absent.pt", 1), Error);
  atomic_write(dir / "junk.pt", "not a model");
  EXPECT_THROW(make_torchscript_segmenter(dir / "junk.pt", 1), Error);
  auto seg = make_torchscript_segmenter(
      save_module(dir / "wrong.pt", "def forward(self, x):\n    return x\n"), 1);
  try {
    seg->segment(two_halves());
    FAIL() << "3-channel output accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("[1, 3, 8, 12]"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace toi::prep
