#pragma once
// Optical flow M (DESIGN.md "Preprocessing"): OpenCV flow between frames t-1 -> t at the model's
// input size, encoded as an HSV-wheel image (hue = direction, value = magnitude clipped at
// prep.flow.max_magnitude, saturation full). Frame 0 of a drive has zero flow (a black image).
#include <memory>
#include <string>

#include <opencv2/core.hpp>

#include "prep/config.h"

namespace toi::prep {

// Reads an image file as RGB; throws toi::Error naming the file when it cannot be decoded.
cv::Mat read_rgb(const std::string& path);  // -> [H, W] CV_8UC3 RGB
// An encoded PNG / JPEG held in `bytes` -> [H, W] CV_8UC3 RGB; toi::Error naming `origin`.
cv::Mat decode_rgb(const std::string& bytes, const std::string& origin);
// Writes an RGB image as PNG atomically (temporary + rename).
void write_rgb_png(const std::string& path, const cv::Mat& rgb);
// Encodes an image as PNG bytes (RGB in, stored as a normal colour PNG).
std::string encode_png(const cv::Mat& image_rgb_or_gray);

// frame: [H, W] CV_8UC3 RGB -> [size, size] CV_8UC3 RGB (area interpolation when shrinking).
cv::Mat resize_frame(const cv::Mat& frame, int size);

// flow: [H, W] CV_32FC2 (dx, dy) pixels -> [H, W] CV_8UC3 RGB HSV-wheel image. Hue (OpenCV
// 0..180) = atan2(dy, dx) in degrees / 2 (0 = pointing right, 90 deg = pointing down), S = 255,
// V = 255 * min(|flow| / max_magnitude, 1).
cv::Mat encode_flow(const cv::Mat& flow, double max_magnitude);
// Inverse of encode_flow up to 8-bit quantisation (magnitudes above max come back as max).
cv::Mat decode_flow(const cv::Mat& image_rgb, double max_magnitude);  // -> CV_32FC2

// Middlebury .flo (magic 202021.25, width, height, then float dx dy per pixel, row-major).
cv::Mat read_flo(const std::string& path);  // -> [H, W] CV_32FC2; throws toi::Error
void write_flo(const std::string& path, const cv::Mat& flow);

// Mean over pixels of |flow - truth| (both [H, W] CV_32FC2, same size).
double average_endpoint_error(const cv::Mat& flow, const cv::Mat& truth);

// Computes flow with the configured method. Not thread-safe; make one per thread.
class FlowEstimator {
 public:
  explicit FlowEstimator(const FlowConfig& config, int input_size = 320);
  ~FlowEstimator();
  FlowEstimator(FlowEstimator&&) noexcept;
  FlowEstimator& operator=(FlowEstimator&&) noexcept;

  // prev, next: [S, S] CV_8UC3 RGB at the input size -> [S, S] CV_32FC2 (dx, dy) pixels.
  cv::Mat compute(const cv::Mat& prev, const cv::Mat& next);
  // prev, next as above -> M: [S, S] CV_8UC3 RGB (encode_flow of compute()).
  cv::Mat compute_image(const cv::Mat& prev, const cv::Mat& next);

  // Streaming: push the next frame of a drive (RGB, any size; resized to S x S) and get M of
  // previous -> this frame, [S, S] CV_8UC3 RGB. The first frame after construction or
  // reset() gets zero flow, as frame 0 of a drive does in the cache.
  cv::Mat push(const cv::Mat& frame_rgb);
  void reset();

  int input_size() const { return input_size_; }

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  FlowConfig config_;
  int input_size_ = 320;
  cv::Mat previous_;  // [S, S] CV_8UC3 RGB of the last pushed frame
};

}  // namespace toi::prep
