#include "prep/saliency.h"

#include <algorithm>
#include <cmath>

#include <opencv2/imgproc.hpp>
#include <opencv2/saliency.hpp>

#include "core/error.h"
#include "prep/flow.h"

namespace toi::prep {

cv::Mat saliency_map(const cv::Mat& image, const std::string& method) {
  if (image.empty() || image.type() != CV_8UC3) throw Error("saliency: expected a non-empty 8-bit RGB image");
  cv::Ptr<cv::saliency::StaticSaliency> algorithm;
  if (method == "spectral") {
    algorithm = cv::saliency::StaticSaliencySpectralResidual::create();
  } else if (method == "fine_grained") {
    algorithm = cv::saliency::StaticSaliencyFineGrained::create();
  } else {
    throw Error("saliency: method '" + method + "' (expected spectral | fine_grained)");
  }
  cv::Mat bgr, raw, map;
  cv::cvtColor(image, bgr, cv::COLOR_RGB2BGR);
  if (!algorithm->computeSaliency(bgr, raw)) throw Error("saliency: OpenCV's " + method + " saliency failed");
  raw.convertTo(map, CV_32F);
  if (map.size() != image.size()) cv::resize(map, map, image.size(), 0, 0, cv::INTER_LINEAR);
  double lo = 0, hi = 0;
  cv::minMaxLoc(map, &lo, &hi);
  if (hi > 0) map = cv::max(map, 0.0) / hi;
  else map.setTo(0);
  return map;
}

std::vector<double> mean_in_boxes(const cv::Mat& map, const std::vector<data::Box>& boxes) {
  std::vector<double> out;
  out.reserve(boxes.size());
  for (const auto& b : boxes) {
    const int x1 = std::clamp(static_cast<int>(std::floor(b.x1)), 0, map.cols);
    const int y1 = std::clamp(static_cast<int>(std::floor(b.y1)), 0, map.rows);
    const int x2 = std::clamp(static_cast<int>(std::ceil(b.x2)), 0, map.cols);
    const int y2 = std::clamp(static_cast<int>(std::ceil(b.y2)), 0, map.rows);
    out.push_back(x2 > x1 && y2 > y1 ? cv::mean(map(cv::Rect(x1, y1, x2 - x1, y2 - y1)))[0] : 0.0);
  }
  return out;
}

std::vector<double> box_saliency(const std::string& image_path, const std::vector<data::Box>& boxes,
                                 const std::string& method) {
  return mean_in_boxes(saliency_map(read_rgb(image_path), method), boxes);
}

}  // namespace toi::prep
