#include "detect/onnx_detector.h"

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <map>
#include <utility>

#include "core/error.h"
#include "core/fs.h"

namespace toi::detect {

namespace {

constexpr int kNumClasses = 80;      // COCO
constexpr int kBoxValues = 4;        // cx, cy, w, h
const cv::Scalar kPadGrey(114, 114, 114);

// One decoded row of the output tensor before NMS, in frame pixels.
struct Candidate {
  cv::Rect2d box;
  float score = 0;
  int class_id = 0;
};

std::string shape_text(const cv::Mat& m) {
  std::string s = "[";
  for (int d = 0; d < m.dims; ++d) s += (d ? ", " : "") + std::to_string(m.size[d]);
  return s + "]";
}

constexpr int kRowValues = kBoxValues + 1 + kNumClasses;  // yolov5 / yolox rows: 85
constexpr int kColumnValues = kBoxValues + kNumClasses;    // yolov8 columns: 84
constexpr int kStrides[] = {8, 16, 32};

std::string expected_shapes(int input_size) {
  const std::string cells = std::to_string(grid_cells(input_size));
  return "[1, " + std::to_string(3 * grid_cells(input_size)) + ", 85] (yolov5), [1, 84, " + cells +
         "] (yolov8) or [1, " + cells + ", 85] (yolox) at detect.input_size " + std::to_string(input_size);
}

const char* layout_name(Layout layout) {
  return layout == Layout::kYolov5 ? "yolov5" : layout == Layout::kYolov8 ? "yolov8" : "yolox";
}

// The cell (column, row) and stride of each yolox output row, in the export's order: stride 8's
// grid row-major, then 16, then 32.
struct GridCell {
  float x, y, stride;
};
std::vector<GridCell> grid_of(int input_size) {
  std::vector<GridCell> cells;
  for (int stride : kStrides) {
    const int n = input_size / stride;
    for (int y = 0; y < n; ++y)
      for (int x = 0; x < n; ++x)
        cells.push_back({static_cast<float>(x), static_cast<float>(y), static_cast<float>(stride)});
  }
  return cells;
}

// Class id -> kept as a road user, from the configured COCO names.
std::vector<bool> road_class_mask(const std::vector<std::string>& classes) {
  const auto& names = coco_class_names();
  std::vector<bool> kept(names.size(), false);
  for (const auto& c : classes) {
    const auto it = std::find(names.begin(), names.end(), c);
    if (it == names.end())
      throw Error("detect.classes: '" + c + "' is not a COCO class name (expected e.g. person, car, truck)");
    kept[static_cast<size_t>(it - names.begin())] = true;
  }
  return kept;
}

void check_config(const DetectConfig& c) {
  if (c.input_size < 32 || c.input_size % 32 != 0)
    throw Error("detect.input_size: expected a positive multiple of 32 (the export's imgsz), got " +
                std::to_string(c.input_size));
  if (!(c.score_threshold >= 0 && c.score_threshold <= 1))
    throw Error("detect.score_threshold: expected a value in [0, 1], got " + std::to_string(c.score_threshold));
  if (!(c.nms_iou >= 0 && c.nms_iou <= 1))
    throw Error("detect.nms_iou: expected a value in [0, 1], got " + std::to_string(c.nms_iou));
  if (c.max_detections < 0)
    throw Error("detect.max_detections: expected >= 0 (0: no limit), got " + std::to_string(c.max_detections));
  road_class_mask(c.classes);
}

// Reads value `k` of candidate `i` whatever the layout: yolov5 / yolox rows [N, 85], yolov8
// columns [84, N].
class OutputView {
 public:
  OutputView(const cv::Mat& out, Layout layout)
      : data_(out.ptr<float>()), rows_(layout != Layout::kYolov8),
        candidates_(rows_ ? out.size[1] : out.size[2]), values_(rows_ ? out.size[2] : out.size[1]) {}
  int candidates() const { return candidates_; }
  float at(int i, int k) const {
    return rows_ ? data_[static_cast<size_t>(i) * values_ + k] : data_[static_cast<size_t>(k) * candidates_ + i];
  }

 private:
  const float* data_;
  bool rows_;
  int candidates_, values_;
};

bool has_objectness(Layout layout) { return layout != Layout::kYolov8; }

// The best class of candidate `i` and its score (yolov5, yolox: x objectness).
std::pair<int, float> best_class(const OutputView& view, int i, Layout layout) {
  const int first = kBoxValues + (has_objectness(layout) ? 1 : 0);
  int best = 0;
  float best_score = view.at(i, first);
  for (int c = 1; c < kNumClasses; ++c) {
    const float s = view.at(i, first + c);
    if (s > best_score) best = c, best_score = s;
  }
  const float objectness = has_objectness(layout) ? view.at(i, kBoxValues) : 1.f;
  return {best, objectness * best_score};
}

// Centre box in the letterboxed input -> x1y1x2y2 in the frame, clipped to it.
cv::Rect2d to_frame(double cx, double cy, double w, double h, const Letterbox& lb) {
  const double W = lb.frame_size.width, H = lb.frame_size.height;
  const double x1 = std::clamp((cx - w / 2 - lb.pad_x) / lb.scale, 0.0, W);
  const double y1 = std::clamp((cy - h / 2 - lb.pad_y) / lb.scale, 0.0, H);
  const double x2 = std::clamp((cx + w / 2 - lb.pad_x) / lb.scale, 0.0, W);
  const double y2 = std::clamp((cy + h / 2 - lb.pad_y) / lb.scale, 0.0, H);
  return {x1, y1, x2 - x1, y2 - y1};
}

// Candidate `i`'s centre box in input pixels: as exported (yolov5, yolov8), or decoded from its
// grid cell (yolox).
cv::Rect2d centre_box(const OutputView& view, int i, Layout layout, const std::vector<GridCell>& grid) {
  if (layout != Layout::kYolox) return {view.at(i, 0), view.at(i, 1), view.at(i, 2), view.at(i, 3)};
  const GridCell& c = grid[static_cast<size_t>(i)];
  return {(view.at(i, 0) + c.x) * c.stride, (view.at(i, 1) + c.y) * c.stride, std::exp(view.at(i, 2)) * c.stride,
          std::exp(view.at(i, 3)) * c.stride};
}

// Road-user candidates with score >= threshold and an area left after clipping, in frame pixels.
std::vector<Candidate> read_candidates(const cv::Mat& out, Layout layout, const Letterbox& lb,
                                       const DetectConfig& config) {
  const std::vector<bool> road = road_class_mask(config.classes);
  const OutputView view(out, layout);
  const std::vector<GridCell> grid = layout == Layout::kYolox ? grid_of(config.input_size) : std::vector<GridCell>{};
  std::vector<Candidate> kept;
  for (int i = 0; i < view.candidates(); ++i) {
    const auto [class_id, score] = best_class(view, i, layout);
    if (!road[static_cast<size_t>(class_id)] || !(score >= config.score_threshold)) continue;
    const cv::Rect2d c = centre_box(view, i, layout, grid);  // (cx, cy, w, h)
    const cv::Rect2d box = to_frame(c.x, c.y, c.width, c.height, lb);
    if (box.width > 0 && box.height > 0) kept.push_back({box, score, class_id});
  }
  return kept;
}

// Indices of `candidates` that survive NMS (within each class, or across classes), best first.
std::vector<int> suppress(const std::vector<Candidate>& candidates, const DetectConfig& config) {
  std::map<int, std::vector<int>> groups;  // class id (or 0 for all) -> candidate indices
  for (int i = 0; i < static_cast<int>(candidates.size()); ++i)
    groups[config.class_wise_nms ? candidates[static_cast<size_t>(i)].class_id : 0].push_back(i);
  std::vector<int> kept;
  for (const auto& [group, members] : groups) {
    std::vector<cv::Rect2d> boxes;
    std::vector<float> scores;
    for (int i : members) {
      boxes.push_back(candidates[static_cast<size_t>(i)].box);
      scores.push_back(candidates[static_cast<size_t>(i)].score);
    }
    std::vector<int> survivors;
    cv::dnn::NMSBoxes(boxes, scores, 0.f, static_cast<float>(config.nms_iou), survivors);
    for (int s : survivors) kept.push_back(members[static_cast<size_t>(s)]);
  }
  std::stable_sort(kept.begin(), kept.end(), [&](int a, int b) {
    return candidates[static_cast<size_t>(a)].score > candidates[static_cast<size_t>(b)].score;
  });
  if (config.max_detections > 0 && static_cast<int>(kept.size()) > config.max_detections)
    kept.resize(static_cast<size_t>(config.max_detections));
  return kept;
}

data::Detection to_detection(const Candidate& c, int frame) {
  data::Detection d;
  d.frame = frame;
  d.box = {static_cast<float>(c.box.x), static_cast<float>(c.box.y), static_cast<float>(c.box.x + c.box.width),
           static_cast<float>(c.box.y + c.box.height)};
  d.score = std::clamp(static_cast<double>(c.score), 0.0, 1.0);
  d.type = coco_class_names()[static_cast<size_t>(c.class_id)];
  return d;
}

cv::dnn::Net load_network(const std::string& path) {
  if (!file_exists(path)) throw Error(path, 0, "detector model not found (--detector expects an ONNX file)");
  cv::dnn::Net net;
  try {
    net = cv::dnn::readNetFromONNX(path);
  } catch (const cv::Exception& e) {
    throw Error(path, 0,
                "OpenCV's DNN module cannot load this ONNX model (" + std::string(e.err) +
                    "); expected a YOLOv5, YOLOv8 or YOLOX export, e.g. `yolo export format=onnx opset=12`");
  }
  if (net.empty()) throw Error(path, 0, "OpenCV's DNN module loaded an empty network from this ONNX file");
  net.setPreferableBackend(cv::dnn::DNN_BACKEND_OPENCV);
  net.setPreferableTarget(cv::dnn::DNN_TARGET_CPU);
  return net;
}

}  // namespace

const std::vector<std::string>& coco_class_names() {
  static const std::vector<std::string> names = {
      "person",        "bicycle",      "car",           "motorcycle",    "airplane",     "bus",
      "train",         "truck",        "boat",          "traffic light", "fire hydrant", "stop sign",
      "parking meter", "bench",        "bird",          "cat",           "dog",          "horse",
      "sheep",         "cow",          "elephant",      "bear",          "zebra",        "giraffe",
      "backpack",      "umbrella",     "handbag",       "tie",           "suitcase",     "frisbee",
      "skis",          "snowboard",    "sports ball",   "kite",          "baseball bat", "baseball glove",
      "skateboard",    "surfboard",    "tennis racket", "bottle",        "wine glass",   "cup",
      "fork",          "knife",        "spoon",         "bowl",          "banana",       "apple",
      "sandwich",      "orange",       "broccoli",      "carrot",        "hot dog",      "pizza",
      "donut",         "cake",         "chair",         "couch",         "potted plant", "bed",
      "dining table",  "toilet",       "tv",            "laptop",        "mouse",        "remote",
      "keyboard",      "cell phone",   "microwave",     "oven",          "toaster",      "sink",
      "refrigerator",  "book",         "clock",         "vase",          "scissors",     "teddy bear",
      "hair drier",    "toothbrush"};
  return names;
}

int grid_cells(int input_size) {
  int cells = 0;
  for (int stride : kStrides) cells += (input_size / stride) * (input_size / stride);
  return cells;
}

cv::Mat letterbox(const cv::Mat& image, int size, Letterbox* info, Placement placement) {
  if (image.empty() || image.type() != CV_8UC3) throw Error("detect: expected a CV_8UC3 frame to letterbox");
  Letterbox lb;
  lb.frame_size = image.size();
  lb.scale = std::min(static_cast<double>(size) / image.cols, static_cast<double>(size) / image.rows);
  const bool centred = placement == Placement::kCentred;
  const auto scaled = [&](int n) {  // YOLOX's preproc truncates, Ultralytics rounds
    return static_cast<int>(centred ? std::lround(n * lb.scale) : static_cast<long>(n * lb.scale));
  };
  const int w = std::min(size, scaled(image.cols)), h = std::min(size, scaled(image.rows));
  // Ultralytics' split: half the padding on each side, the odd pixel at the bottom / right.
  const double dw = (size - w) / 2.0, dh = (size - h) / 2.0;
  lb.pad_x = centred ? static_cast<int>(std::lround(dw - 0.1)) : 0;
  lb.pad_y = centred ? static_cast<int>(std::lround(dh - 0.1)) : 0;
  const int right = size - w - lb.pad_x, bottom = size - h - lb.pad_y;
  cv::Mat resized, padded;
  if (w == image.cols && h == image.rows)
    resized = image;
  else
    cv::resize(image, resized, cv::Size(w, h), 0, 0, cv::INTER_LINEAR);
  cv::copyMakeBorder(resized, padded, lb.pad_y, bottom, lb.pad_x, right, cv::BORDER_CONSTANT, kPadGrey);
  if (info) *info = lb;
  return padded;
}

Layout output_layout(const cv::Mat& out, const std::string& requested, const std::string& origin, int input_size) {
  const bool three_d = out.dims == 3 && out.size[0] == 1 && out.type() == CV_32F;
  const int cells = grid_cells(input_size);
  const bool rows = three_d && out.size[2] == kRowValues && out.size[1] > 0;        // [1, N, 85]
  const bool columns = three_d && out.size[1] == kColumnValues && out.size[2] > 0;  // [1, 84, N]
  const auto fail = [&](const std::string& why) {
    return Error(origin, 0, "detector output " + shape_text(out) + why + "; expected " + expected_shapes(input_size) +
                                " for the 80 COCO classes");
  };
  if (requested == "yolov5" && rows) return Layout::kYolov5;
  if (requested == "yolov8" && columns) return Layout::kYolov8;
  if (requested == "yolox" && rows && out.size[1] == cells) return Layout::kYolox;
  if (requested == "yolov5" || requested == "yolov8" || requested == "yolox")
    throw fail(" is not the " + requested + " layout");
  if (requested != "auto")
    throw Error("detect.layout: expected auto, yolov5, yolov8 or yolox, got '" + requested + "'");
  const bool yolox = rows && out.size[1] == cells, v5 = rows && out.size[1] == 3 * cells;
  const bool v8 = columns && out.size[2] == cells;
  if (int(yolox) + int(v5) + int(v8) > 1) throw fail(" fits two layouts: set detect.layout");
  if (yolox) return Layout::kYolox;
  if (v5) return Layout::kYolov5;
  if (v8) return Layout::kYolov8;
  if (out.type() != CV_32F && !out.empty()) throw fail(" is not float32");
  if (rows || columns)
    throw fail(" has " + std::to_string(rows ? out.size[1] : out.size[2]) +
               " candidates, which fits no layout at this input size (is detect.input_size the export's imgsz?); "
               "set detect.layout to force one");
  throw fail(" has no known layout");
}

std::vector<data::Detection> decode_output(const cv::Mat& out, const Letterbox& box, const DetectConfig& config,
                                           int frame, const std::string& origin) {
  const Layout layout = output_layout(out, config.layout, origin, config.input_size);
  const cv::Mat dense = out.isContinuous() ? out : out.clone();
  const std::vector<Candidate> candidates = read_candidates(dense, layout, box, config);
  std::vector<data::Detection> detections;
  for (int i : suppress(candidates, config))
    detections.push_back(to_detection(candidates[static_cast<size_t>(i)], frame));
  return detections;
}

OnnxDetector::OnnxDetector(const std::string& model_path, DetectConfig config)
    : model_path_(model_path), config_(std::move(config)) {
  check_config(config_);
  net_ = load_network(model_path_);
  const int s = config_.input_size;
  const cv::Mat grey = cv::Mat(s, s, CV_8UC3, kPadGrey);
  layout_ = output_layout(forward(cv::dnn::blobFromImage(grey, 1.0, cv::Size(), cv::Scalar(), false, false, CV_32F)),
                          config_.layout, model_path_, s);
  config_.layout = layout_name(layout_);  // decode_output then reads the resolved layout
}

cv::Mat OnnxDetector::forward(const cv::Mat& blob) {
  net_.setInput(blob);
  try {
    return net_.forward();  // [1, N, 85] (yolov5, yolox) or [1, 84, N] (yolov8)
  } catch (const cv::Exception& e) {
    throw Error(model_path_, 0,
                "OpenCV's DNN module failed to run the detector on a [1, 3, " + std::to_string(config_.input_size) +
                    ", " + std::to_string(config_.input_size) + "] input (" + std::string(e.err) +
                    "); is detect.input_size the export's imgsz?");
  }
}

std::vector<data::Detection> OnnxDetector::detect(const cv::Mat& image, int frame, PixelOrder order) {
  // Ultralytics: centred, RGB in [0, 1]; YOLOX: top-left, BGR in [0, 255].
  const bool yolox = layout_ == Layout::kYolox;
  Letterbox lb;
  const cv::Mat input = letterbox(image, config_.input_size, &lb, yolox ? Placement::kTopLeft : Placement::kCentred);
  const bool network_wants_rgb = !yolox, frame_is_rgb = order == PixelOrder::kRgb;
  const cv::Mat blob = cv::dnn::blobFromImage(input, yolox ? 1.0 : 1.0 / 255.0, cv::Size(), cv::Scalar(),
                                              /*swapRB=*/network_wants_rgb != frame_is_rgb, /*crop=*/false, CV_32F);
  return decode_output(forward(blob), lb, config_, frame, model_path_);  // blob: [1, 3, S, S]
}

}  // namespace toi::detect
