#pragma once
// Config of the detector front end (`toi detect`, `--detector` of `toi track` / `toi predict`): a
// COCO-trained YOLO (Ultralytics YOLOv5 / YOLOv8, Megvii YOLOX) exported to ONNX, run through
// OpenCV's DNN module. The model file itself is given on the command line (--detector), not
// here. docs/inference.md describes the layouts.
#include <string>
#include <vector>

#include "core/config_fields.h"

namespace toi::detect {

struct DetectConfig {
  int input_size = 640;          // square network input (pixels); must equal the export's imgsz
  std::string layout = "auto";   // auto | yolov5 ([1, N, 5 + 80]) | yolov8 ([1, 4 + 80, N]) |
                                 // yolox ([1, cells, 5 + 80], undecoded grid; onnx_detector.h)
  double score_threshold = 0.25;  // keep candidates with score >= this (v5: objectness x class)
  double nms_iou = 0.45;         // NMS drops a box overlapping a better one by IoU > this
  bool class_wise_nms = true;    // NMS within each class (a car and a truck on one spot both stay)
  int max_detections = 300;      // per frame after NMS, best first (0 = no limit)
  // COCO class names kept, as road users; every other class is dropped. The name is the type.
  std::vector<std::string> classes = {"person", "bicycle", "car", "motorcycle", "bus", "truck"};

  template <class V>
  void visit(V& v) {
    v.field("input_size", input_size, "square network input in pixels (the export's imgsz; a multiple of 32)");
    v.choice("layout", layout, {"auto", "yolov5", "yolov8", "yolox"},
             "output layout: yolov5 [1, 3 x cells, 5 + 80], yolov8 [1, 4 + 80, cells], yolox [1, cells, 5 + 80] "
             "(cells = grid cells of strides 8, 16, 32 at input_size); auto: from the shape and input_size");
    v.field("score_threshold", score_threshold, "keep candidates with score >= this (yolov5: objectness x class)");
    v.field("nms_iou", nms_iou, "non-maximum suppression: drop a box overlapping a better one by IoU > this");
    v.field("class_wise_nms", class_wise_nms, "suppress within each class only (false: across classes)");
    v.field("max_detections", max_detections, "detections kept per frame after NMS, best first (0: all)");
    v.field("classes", classes,
            "COCO class names kept as road users (the detection's type); others are dropped");
  }
};

}  // namespace toi::detect
