#pragma once
// A COCO-trained YOLO object detector (YOLOv5, YOLOv8, YOLOX) exported to ONNX, run through OpenCV's DNN module (no
// LibTorch): letterbox the frame, run the network, decode its output tensor, map the boxes back
// to the frame, keep the road-user classes, non-maximum suppression. The decoding steps are pure
// functions over the output tensor, so they are tested without a network.
//
// Output layouts (80 COCO classes; cells = the grid cells of strides 8, 16 and 32 at the input
// size S, (S/8)^2 + (S/16)^2 + (S/32)^2: 8400 at 640, 3549 at 416):
//   yolov5  [1, 3 x cells, 5 + 80]  rows (cx, cy, w, h, objectness, 80 class scores) in input
//                                   pixels; score = objectness x class
//   yolov8  [1, 4 + 80, cells]      columns (cx, cy, w, h, 80 class scores) in input pixels;
//                                   score = class, no objectness
//   yolox   [1, cells, 5 + 80]      rows per grid cell (stride 8's 80 x 80 first, row-major, then
//                                   16, 32): (dx, dy, log w, log h) in cell units, objectness and
//                                   class scores after the sigmoid (Megvii's export without
//                                   decode_in_inference); centre = (cell + d) x stride, size =
//                                   exp(log) x stride; score = objectness x class
// Preprocessing follows the family: Ultralytics letterboxes centred, RGB in [0, 1]; YOLOX puts
// the image at the top-left, BGR in [0, 255] (no normalisation), pad 114 for both.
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

// Where a letterbox puts the image: centred (Ultralytics: the padding split evenly, the odd
// pixel at the bottom / right; the size rounded) or at the top-left (YOLOX: all padding right and
// below; the size truncated, as its `preproc` does).
enum class Placement { kCentred, kTopLeft };

// Fits `image` ([H, W] CV_8UC3) into [size, size] as YOLO exports expect: scale = min(size / W,
// size / H), bilinear resize, the border padded with grey 114.
cv::Mat letterbox(const cv::Mat& image, int size, Letterbox* info, Placement placement = Placement::kCentred);

enum class Layout { kYolov5, kYolov8, kYolox };

// Grid cells of strides 8, 16 and 32 at a square input of `input_size` pixels.
int grid_cells(int input_size);

// The layout of an output tensor `out` of a network with a square input of `input_size`, from its
// shape and `requested` (auto | yolov5 | yolov8 | yolox). auto: [1, 84, cells] is yolov8, [1,
// cells, 85] yolox, [1, 3 x cells, 85] yolov5; any other shape fits none and is refused (a wrong
// detect.input_size is the usual cause). A forced layout needs only its shape ([1, N, 85] /
// [1, 84, N]; yolox exactly N = cells). Throws toi::Error(origin, 0, ...) naming the shape found
// and the ones expected.
Layout output_layout(const cv::Mat& out, const std::string& requested, const std::string& origin, int input_size);

// out: [1, N, 85] (yolov5, yolox) or [1, 84, N] (yolov8) CV_32F, in the letterboxed input.
// Returns the detections of frame `frame` in frame pixels: road-user classes of `config` only,
// score >= config.score_threshold, clipped to the frame (boxes left without area dropped), after
// NMS, best first. Throws toi::Error(origin, 0, ...) for a tensor of another layout.
std::vector<data::Detection> decode_output(const cv::Mat& out, const Letterbox& box, const DetectConfig& config,
                                           int frame, const std::string& origin);

// Channel order of the frames given to OnnxDetector::detect (the network itself wants RGB).
enum class PixelOrder { kBgr, kRgb };

class OnnxDetector {
 public:
  // Loads `model_path` and resolves its layout. Throws toi::Error(model_path, 0, ...) when the file
  // is missing, OpenCV's DNN module cannot load or run it, its output fits no layout (or not the
  // one forced), or `config` is out of range (sizes, thresholds, class names).
  OnnxDetector(const std::string& model_path, DetectConfig config);

  // Detections of one frame ([H, W] CV_8UC3), numbered `frame` (decode_output). Throws
  // toi::Error naming the model when the forward pass fails or its output has neither layout.
  std::vector<data::Detection> detect(const cv::Mat& image, int frame, PixelOrder order = PixelOrder::kBgr);

  const DetectConfig& config() const { return config_; }
  const std::string& model_path() const { return model_path_; }
  // The layout of this network's output, resolved at load time from one forward pass of a grey
  // frame (it decides the preprocessing before the first real frame).
  Layout layout() const { return layout_; }

 private:
  cv::Mat forward(const cv::Mat& blob);  // [1, 3, S, S] -> the raw output tensor

  std::string model_path_;
  DetectConfig config_;
  cv::dnn::Net net_;
  Layout layout_ = Layout::kYolov5;
};

}  // namespace toi::detect
