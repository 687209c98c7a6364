#pragma once
// A COCO-trained YOLO object detector exported to ONNX, run through OpenCV's DNN module (no
// LibTorch): letterbox the frame, run the network, decode its output tensor, map the boxes back
// to the frame, keep the road-user classes, non-maximum suppression. The decoding steps are pure
// functions over the output tensor, so they are tested without a network.
//
// Output layouts (80 COCO classes; box centre, width and height in network-input pixels):
//   yolov5  [1, N, 5 + 80]  rows (cx, cy, w, h, objectness, 80 class scores); score = obj x class
//   yolov8  [1, 4 + 80, N]  columns (cx, cy, w, h, 80 class scores); score = class, no objectness
#include <opencv2/core.hpp>
#include <opencv2/dnn.hpp>

#include <string>
#include <vector>

#include "data/types.h"
#include "detect/config.h"

namespace toi::detect {

// The 80 COCO class names in the order of the detector's class scores (index = class id).
const std::vector<std::string>& coco_class_names();

// How a frame was fitted into the square network input: resized by `scale` (aspect kept), then
// padded by `pad_x` columns on the left and `pad_y` rows on the top (the rest on the other side).
struct Letterbox {
  double scale = 1;
  int pad_x = 0, pad_y = 0;
  cv::Size frame_size;  // the original frame (width, height), where boxes are clipped
};

// Fits `image` ([H, W] CV_8UC3) into [size, size] as YOLO exports expect: scale = min(size / W,
// size / H), bilinear resize, the border padded with grey 114, split evenly as Ultralytics does.
cv::Mat letterbox(const cv::Mat& image, int size, Letterbox* info);

enum class Layout { kYolov5, kYolov8 };

// The layout of an output tensor `out` from its shape and `requested` (auto | yolov5 | yolov8).
// Throws toi::Error(origin, 0, ...) naming the shape found and the ones expected.
Layout output_layout(const cv::Mat& out, const std::string& requested, const std::string& origin);

// out: [1, N, 85] (yolov5) or [1, 84, N] (yolov8) CV_32F, boxes in the letterboxed input.
// Returns the detections of frame `frame` in frame pixels: road-user classes of `config` only,
// score >= config.score_threshold, clipped to the frame (boxes left without area dropped), after
// NMS, best first. Throws toi::Error(origin, 0, ...) for a tensor of another layout.
std::vector<data::Detection> decode_output(const cv::Mat& out, const Letterbox& box, const DetectConfig& config,
                                           int frame, const std::string& origin);

// Channel order of the frames given to OnnxDetector::detect (the network itself wants RGB).
enum class PixelOrder { kBgr, kRgb };

class OnnxDetector {
 public:
  // Loads `model_path`. Throws toi::Error(model_path, 0, ...) when the file is missing, OpenCV's
  // DNN module cannot load it, or `config` is out of range (sizes, thresholds, class names).
  OnnxDetector(const std::string& model_path, DetectConfig config);

  // Detections of one frame ([H, W] CV_8UC3), numbered `frame` (decode_output). Throws
  // toi::Error naming the model when the forward pass fails or its output has neither layout.
  std::vector<data::Detection> detect(const cv::Mat& image, int frame, PixelOrder order = PixelOrder::kBgr);

  const DetectConfig& config() const { return config_; }
  const std::string& model_path() const { return model_path_; }

 private:
  std::string model_path_;
  DetectConfig config_;
  cv::dnn::Net net_;
};

}  // namespace toi::detect
