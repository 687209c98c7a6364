#pragma once
// Config of preprocessing: optical flow M, semantic maps G, lanes L, all at the model's input size.
#include <string>

#include "core/config_fields.h"

namespace toi::prep {

struct FlowConfig {
  std::string method = "dis";  // dis | farneback | tvl1
  double max_magnitude = 20.0; // HSV value saturates at this flow magnitude (pixels at input size)
  std::string dis_preset = "fast";  // cv::DISOpticalFlow preset: ultrafast | fast | medium
  double farneback_pyr_scale = 0.5; // Farneback: image scale between pyramid levels
  int farneback_levels = 3;         // Farneback: pyramid levels
  int farneback_winsize = 15;       // Farneback: averaging window (px)
  int farneback_iterations = 3;     // Farneback: iterations per level
  double tvl1_tau = 0.25;           // TV-L1: time step
  double tvl1_lambda = 0.15;        // TV-L1: data term weight
  int tvl1_scales = 5;              // TV-L1: pyramid scales
  int tvl1_warps = 5;               // TV-L1: warps per scale

  template <class V>
  void visit(V& v) {
    v.choice("method", method, {"dis", "farneback", "tvl1"}, "OpenCV optical flow method");
    v.field("max_magnitude", max_magnitude, "flow magnitude (px) mapped to full HSV value");
    v.choice("dis_preset", dis_preset, {"ultrafast", "fast", "medium"}, "DIS preset");
    v.field("farneback_pyr_scale", farneback_pyr_scale, "Farneback pyramid scale");
    v.field("farneback_levels", farneback_levels, "Farneback pyramid levels");
    v.field("farneback_winsize", farneback_winsize, "Farneback window size (px)");
    v.field("farneback_iterations", farneback_iterations, "Farneback iterations per level");
    v.field("tvl1_tau", tvl1_tau, "TV-L1 time step");
    v.field("tvl1_lambda", tvl1_lambda, "TV-L1 data term weight");
    v.field("tvl1_scales", tvl1_scales, "TV-L1 pyramid scales");
    v.field("tvl1_warps", tvl1_warps, "TV-L1 warps per scale");
  }
};

// The built-in classical lane detector (prep/lanes.h), in pixels of its work_size square.
struct LaneDetectorConfig {
  int work_size = 320;          // frames are resized to work_size x work_size first
  double roi_top = 0.62;        // region of interest: rows below roi_top * height
  int canny_low = 30;           // gradient cue: Canny thresholds
  int canny_high = 90;
  int ridge_min_contrast = 25;  // marking cue: brighter than the road beside it by this much
  int white_min_value = 110;    // colour cue: white markings (HSV value >=, saturation <=)
  int white_max_saturation = 60;
  int hough_threshold = 15;     // probabilistic Hough: votes, min length, max gap (px)
  int hough_min_length = 10;
  int hough_max_gap = 8;
  double min_abs_slope = 0.3;   // segments flatter than |dy/dx| < this are ignored
  double group_distance = 0.06; // segments join a lane when their lines meet the bottom row
                                // within this fraction of the width
  int min_support = 25;         // a lane needs at least this many marking pixels
  double min_span = 0.3;        // ... and to span this fraction of the region's height
  double smoothing = 0.5;       // temporal EMA weight of the previous frame (0: none)

  template <class V>
  void visit(V& v) {
    v.field("work_size", work_size, "detector works on a work_size x work_size frame");
    v.field("roi_top", roi_top, "region of interest starts at this fraction of the height");
    v.field("canny_low", canny_low, "Canny low threshold");
    v.field("canny_high", canny_high, "Canny high threshold");
    v.field("ridge_min_contrast", ridge_min_contrast, "marking: minimum brightness above the road beside it");
    v.field("white_min_value", white_min_value, "white marking: minimum HSV value");
    v.field("white_max_saturation", white_max_saturation, "white marking: maximum HSV saturation");
    v.field("hough_threshold", hough_threshold, "Hough votes");
    v.field("hough_min_length", hough_min_length, "Hough minimum segment length (px)");
    v.field("hough_max_gap", hough_max_gap, "Hough maximum gap (px)");
    v.field("min_abs_slope", min_abs_slope, "ignore segments with |dy/dx| below this");
    v.field("group_distance", group_distance, "lane grouping distance at the bottom row (fraction of width)");
    v.field("min_support", min_support, "minimum marking pixels of a lane");
    v.field("min_span", min_span, "minimum vertical extent of a lane (fraction of the region height)");
    v.field("smoothing", smoothing, "temporal smoothing: weight of the previous frame's lane");
  }
};

struct LaneConfig {
  double row_bottom = 1.0;  // normalised y of the lowest of the 10 fixed rows
  double row_top = 0.55;    // normalised y of the highest of the 10 fixed rows
  std::string missing = "error";  // culane: a missing .lines.txt is an error | empty (no lanes)
  LaneDetectorConfig detector;

  template <class V>
  void visit(V& v) {
    v.field("row_bottom", row_bottom, "normalised y of lane row 0 (bottom)");
    v.field("row_top", row_top, "normalised y of lane row 9 (top)");
    v.choice("missing", missing, {"error", "empty"}, "culane: missing .lines.txt is an error or no lanes");
    v.section("detector", detector);
  }
};

struct PrepConfig {
  int input_size = 320;        // V, M, G resized to input_size x input_size
  FlowConfig flow;
  std::string lanes = "detect";    // detect | culane:DIR
  std::string semantic = "none";   // none | png:DIR | torchscript:FILE
  std::string semantic_size_mismatch = "resize";  // label PNG not of the frame's size: resize | error
  int segmenter_size = 0;          // torchscript input side (0: the frame's own size)
  int threads = 2;                 // worker threads over frames
  LaneConfig lane;

  template <class V>
  void visit(V& v) {
    v.field("input_size", input_size, "frames, flow and semantic maps are resized to this square");
    v.section("flow", flow);
    v.field("lanes", lanes, "lane source: detect | culane:DIR");
    v.field("semantic", semantic, "semantic source: none | png:DIR | torchscript:FILE");
    v.choice("semantic_size_mismatch", semantic_size_mismatch, {"resize", "error"},
             "label PNG of another size than the frame: resize (nearest, warns) | error");
    v.field("segmenter_size", segmenter_size, "torchscript model input side (0: frame size)");
    v.field("threads", threads, "worker threads over frames");
    v.section("lane", lane);
  }
};

}  // namespace toi::prep
