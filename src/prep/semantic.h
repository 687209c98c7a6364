#pragma once
// Semantic maps G (DESIGN.md "Semantic maps"): Cityscapes train-id label maps (user PNGs or a
// segmentation model) coloured with the Cityscapes palette at the model's input size.
#include <array>
#include <memory>
#include <string>

#include <opencv2/core.hpp>

#include "prep/config.h"

namespace toi::prep {

constexpr int kNumCityscapesClasses = 19;  // train ids 0..18 (road .. bicycle)
constexpr int kIgnoreLabel = 255;          // Cityscapes "ignore": coloured black

// Cityscapes palette of train ids 0..18, RGB.
const std::array<cv::Vec3b, kNumCityscapesClasses>& cityscapes_palette();

// train ids [H, W] CV_8UC1 -> [H, W] CV_8UC3 RGB. Throws toi::Error(origin, 0, ...) naming the
// first unknown value (not 0..18 or 255).
cv::Mat colour_labels(const cv::Mat& train_ids, const std::string& origin);

// Reads a label PNG (single channel, train ids). When its size differs from expected_width x
// expected_height (both > 0): config.semantic_size_mismatch = "resize" resizes it with nearest
// neighbour (and `*resized` is set), "error" throws toi::Error naming the file and both sizes.
// A missing or undecodable file throws toi::Error naming it.
cv::Mat read_label_png(const std::string& path, int expected_width, int expected_height,
                       const PrepConfig& config, bool* resized = nullptr);  // -> CV_8UC1

// A segmentation model: RGB frame -> train ids at the frame's size. Implementations: the
// TorchScript one (prep/torchscript_segmenter.h, a separate library that links LibTorch).
class Segmenter {
 public:
  virtual ~Segmenter() = default;
  // frame: [H, W] CV_8UC3 RGB -> [H, W] CV_8UC1 train ids 0..18.
  virtual cv::Mat segment(const cv::Mat& frame_rgb) = 0;
  // Identity recorded in the manifest (e.g. the model file and its content hash).
  virtual std::string describe() const = 0;
};

}  // namespace toi::prep
