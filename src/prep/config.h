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

// The built-in classical lane detector (prep/lanes.h). Distances across the road are in metres
// on the ground, turned into pixels of a row by the flat-road perspective: at normalised row y
// one metre spans metre_at_bottom * (y - horizon) / (1 - horizon) of the width.
struct LaneDetectorConfig {
  int work_width = 640;         // frames are resized to work_width x work_height first (keeps
  int work_height = 320;        // thin far dashes a few pixels wide)
  double horizon = 0.46;        // normalised row of the level road's vanishing point (KITTI 172.85/375)
  double metre_at_bottom = 0.099;  // width fraction 1 m across the road spans at the bottom row
                                // (KITTI camera: f 721.5 px, 1.65 m high, 1242 px wide)
  double roi_top = 0.52;        // region of interest: rows below roi_top * height
  double ridge_offset_m = 0.4;  // marking cue: a pixel is compared with the road this far to
  int ridge_min_contrast = 25;  // its left AND right, and must be brighter than both by this much
  double ridge_symmetry = 0.6;  // ... and the smaller of the two contrasts at least this fraction
                                // of the larger (a curb is brighter than the road, not than the sidewalk)
  double max_marking_m = 0.5;   // wider bright runs (zebra stripes, sidewalks) are not markings
  int white_min_value = 100;    // colour cue: white markings (HSV value >=, saturation <=) or yellow
  int white_max_saturation = 60;
  int hough_threshold = 10;     // probabilistic Hough on the markings' centre points: votes,
  int hough_min_length = 8;     // minimum length and maximum gap (px)
  int hough_max_gap = 10;
  double min_abs_slope = 0.25;  // segments flatter than |dy/dx| < this are ignored (stop lines)
  double group_distance_m = 0.5;  // a segment or point joins a lane whose line passes this close
  int min_group_support = 28;   // a group of segments needs this much summed length (px) to compete
                                // for the marking points
  double merge_distance_m = 0.7;  // lanes closer than this are one marking (double lines)
  int min_rows = 10;            // a lane needs marking points on at least this many rows
  double min_span = 0.25;       // ... spanning this fraction of the region's height
  double max_turn_slope = 0.5;  // a quadratic x(y) whose dx/dy changes sign over the lane and
                                // exceeds this at one end is replaced by the straight line
  double smoothing = 0.5;       // temporal EMA weight of the previous frame (0: none)

  template <class V>
  void visit(V& v) {
    v.field("work_width", work_width, "detector works on a work_width x work_height frame");
    v.field("work_height", work_height, "detector works on a work_width x work_height frame");
    v.field("horizon", horizon, "normalised row of the vanishing point of a level road");
    v.field("metre_at_bottom", metre_at_bottom, "fraction of the width 1 m across the road spans at the bottom row");
    v.field("roi_top", roi_top, "region of interest starts at this fraction of the height");
    v.field("ridge_offset_m", ridge_offset_m, "marking: compared with the road this far left and right (m)");
    v.field("ridge_min_contrast", ridge_min_contrast, "marking: minimum brightness above the road on both sides");
    v.field("ridge_symmetry", ridge_symmetry, "marking: smaller side contrast at least this fraction of the larger");
    v.field("max_marking_m", max_marking_m, "marking: maximum width (m); wider bright runs are ignored");
    v.field("white_min_value", white_min_value, "white marking: minimum HSV value");
    v.field("white_max_saturation", white_max_saturation, "white marking: maximum HSV saturation");
    v.field("hough_threshold", hough_threshold, "Hough votes");
    v.field("hough_min_length", hough_min_length, "Hough minimum segment length (px)");
    v.field("hough_max_gap", hough_max_gap, "Hough maximum gap (px)");
    v.field("min_abs_slope", min_abs_slope, "ignore segments with |dy/dx| below this");
    v.field("group_distance_m", group_distance_m, "a segment joins a lane whose line passes this close (m)");
    v.field("min_group_support", min_group_support, "minimum summed Hough segment length of a lane candidate (px)");
    v.field("merge_distance_m", merge_distance_m, "lanes closer than this are one marking (m)");
    v.field("min_rows", min_rows, "minimum rows with marking points of a lane");
    v.field("min_span", min_span, "minimum vertical extent of a lane (fraction of the region height)");
    v.field("max_turn_slope", max_turn_slope, "quadratic fits turning (dx/dy sign change, beyond this) become lines");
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

// Ego yaw rate estimated from the video itself (ego_motion.h), for drives without an IMU.
struct EgoMotionConfig {
  int max_corners = 600;          // background corners tracked per frame pair
  double corner_quality = 0.01;   // goodFeaturesToTrack quality level
  double min_distance_px = 8;     // ... minimum distance between corners
  double object_margin_px = 6;    // object boxes grown by this much are masked out (moving things)
  double forward_backward_px = 1.0;  // a track is kept when LK back-tracks to within this
  double ransac_px = 0.5;         // findEssentialMat RANSAC threshold (pixels) ...
  double ransac_per_motion = 0.02;  // ... plus this times the median corner motion (LK errors grow with it)
  int min_inliers = 30;           // fewer inliers: the frame pair has no estimate (interpolated)
  double still_px = 0.3;          // median corner motion below this: the ego is still, yaw 0
  int smooth_frames = 3;          // centred moving average over this many frames (1: none)

  template <class V>
  void visit(V& v) {
    v.field("max_corners", max_corners, "background corners tracked per frame pair");
    v.field("corner_quality", corner_quality, "goodFeaturesToTrack quality level");
    v.field("min_distance_px", min_distance_px, "minimum distance between corners (px)");
    v.field("object_margin_px", object_margin_px, "object boxes grown by this are masked out (px)");
    v.field("forward_backward_px", forward_backward_px, "LK forward-backward error to keep a track (px)");
    v.field("ransac_px", ransac_px, "essential-matrix RANSAC threshold (px) ...");
    v.field("ransac_per_motion", ransac_per_motion, "... plus this times the median corner motion");
    v.field("min_inliers", min_inliers, "fewer RANSAC inliers: no estimate for the frame pair");
    v.field("still_px", still_px, "median corner motion below this: ego still, yaw rate 0 (px)");
    v.field("smooth_frames", smooth_frames, "centred moving average of the yaw rate (frames, 1: none)");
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
  EgoMotionConfig ego;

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
    v.section("ego", ego);
  }
};

}  // namespace toi::prep
