#include "prep/semantic.h"

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "core/error.h"
#include "core/fs.h"

namespace toi::prep {

const std::array<cv::Vec3b, kNumCityscapesClasses>& cityscapes_palette() {
  // Cityscapes train ids: road, sidewalk, building, wall, fence, pole, traffic light, traffic
  // sign, vegetation, terrain, sky, person, rider, car, truck, bus, train, motorcycle, bicycle.
  static const std::array<cv::Vec3b, kNumCityscapesClasses> palette = {{
      {128, 64, 128}, {244, 35, 232}, {70, 70, 70},   {102, 102, 156}, {190, 153, 153},
      {153, 153, 153}, {250, 170, 30}, {220, 220, 0},  {107, 142, 35},  {152, 251, 152},
      {70, 130, 180},  {220, 20, 60},  {255, 0, 0},    {0, 0, 142},     {0, 0, 70},
      {0, 60, 100},    {0, 80, 100},   {0, 0, 230},    {119, 11, 32},
  }};
  return palette;
}

cv::Mat colour_labels(const cv::Mat& train_ids, const std::string& origin) {
  CV_Assert(train_ids.type() == CV_8UC1);
  const auto& palette = cityscapes_palette();
  cv::Mat out(train_ids.size(), CV_8UC3);
  for (int y = 0; y < train_ids.rows; ++y) {
    const uchar* l = train_ids.ptr<uchar>(y);
    auto* o = out.ptr<cv::Vec3b>(y);
    for (int x = 0; x < train_ids.cols; ++x) {
      if (l[x] < kNumCityscapesClasses) {
        o[x] = palette[l[x]];
      } else if (l[x] == kIgnoreLabel) {
        o[x] = cv::Vec3b(0, 0, 0);
      } else {
        throw Error(origin, 0,
                    "unknown class id " + std::to_string(int(l[x])) + " at pixel (" +
                        std::to_string(x) + ", " + std::to_string(y) +
                        ") (expected Cityscapes train ids 0..18 or 255 = ignore)");
      }
    }
  }
  return out;
}

cv::Mat read_label_png(const std::string& path, int expected_width, int expected_height,
                       const PrepConfig& config, bool* resized) {
  if (resized) *resized = false;
  if (!file_exists(path)) throw Error(path, 0, "semantic label map not found (missing frame)");
  cv::Mat labels = cv::imread(path, cv::IMREAD_UNCHANGED);
  if (labels.empty()) throw Error(path, 0, "cannot decode label map (expected a PNG)");
  if (labels.depth() != CV_8U)
    throw Error(path, 0, "label map must be 8-bit (Cityscapes train ids), got another depth");
  if (labels.channels() != 1) {
    // A grey PNG saved as RGB is accepted only when its channels agree.
    std::vector<cv::Mat> ch;
    cv::split(labels, ch);
    for (size_t c = 1; c < ch.size() && c < 3; ++c)
      if (cv::countNonZero(ch[c] != ch[0]) != 0)
        throw Error(path, 0, "label map must be single-channel train ids (got a colour image)");
    labels = ch[0];
  }
  if (expected_width > 0 && expected_height > 0 &&
      (labels.cols != expected_width || labels.rows != expected_height)) {
    const std::string sizes = std::to_string(labels.cols) + "x" + std::to_string(labels.rows) +
                              " (expected the frame's " + std::to_string(expected_width) + "x" +
                              std::to_string(expected_height) + ")";
    if (config.semantic_size_mismatch == "error")
      throw Error(path, 0, "label map is " + sizes + "; prep.semantic_size_mismatch=error");
    cv::Mat out;
    cv::resize(labels, out, cv::Size(expected_width, expected_height), 0, 0, cv::INTER_NEAREST);
    labels = out;
    if (resized) *resized = true;
  }
  return labels;
}

}  // namespace toi::prep
