#pragma once
// Lanes L (DESIGN.md "Lanes L"): CULane import, a built-in classical detector, the fixed
// 4 x 10 x 2 resampling, and CULane-style scoring (30 px wide lanes, IoU > 0.5, Hungarian).
#include <vector>

#include <opencv2/core.hpp>

#include "data/types.h"
#include "prep/cache.h"
#include "prep/config.h"

namespace toi::prep {

using Polyline = std::vector<cv::Point2f>;  // points (x, y); units stated where used

// The normalised image rows (y / height) lanes are sampled at: row 0 = config.row_bottom, row 9
// = config.row_top, evenly spaced.
std::array<float, kLaneRows> lane_rows(const LaneConfig& config);

// lanes: polylines in normalised coordinates [0, 1] -> L. Each lane is sorted by y; at each
// fixed row x is interpolated linearly, and extrapolated from the nearest end segment outside
// the lane's y range, clamped to [0, 1]. Lanes with fewer than 2 distinct rows are dropped.
// With more than 4 lanes the 4 whose bottom x is nearest the image centre are kept.
FrameLanes resample_lanes(const std::vector<Polyline>& lanes, const LaneConfig& config);

// CULane lanes in pixels of a width x height frame -> L (normalises, then resample_lanes).
FrameLanes lanes_from_culane(const std::vector<data::Lane>& lanes, int width, int height,
                             const LaneConfig& config);

// The built-in classical lane detector (docs/prepare.md "Lanes L"): region of interest below
// the horizon, a row-wise marking cue (a thin white/yellow ridge brighter than the road on both
// sides, widths in metres through the flat-road perspective), probabilistic Hough segments on the
// markings' centre points, grouping by the lane line they lie on, a per-lane x(y) fit (quadratic
// for gentle curves), merging of double lines, up to two lanes each side of the ego, and temporal
// smoothing of each lane across consecutive frames. Meant for straight and gently curved road;
// prep/lane_eval.h scores it. Not thread-safe (it keeps state); one per drive.
class LaneDetector {
 public:
  explicit LaneDetector(const LaneConfig& config);
  // frame: [H, W] CV_8UC3 RGB (any size; resized to detector.work_width x work_height inside).
  // Returns L with polylines normalised to [0, 1].
  FrameLanes detect(const cv::Mat& frame_rgb);
  void reset();  // forget the temporal state (start of a drive, or a gap in frames)

 private:
  LaneConfig config_;
  std::vector<Polyline> previous_;  // smoothed lanes of the last frame, normalised
};

// Minimum-cost assignment (Hungarian / Kuhn-Munkres, O(n^3)) of a rows x cols cost matrix
// (rectangular allowed). Returns, per row, the assigned column or -1 (when rows > cols).
std::vector<int> hungarian(const std::vector<std::vector<double>>& cost);

// CULane-style score of predicted vs true lanes in one frame: both drawn as polylines
// `line_width` px wide on a width x height canvas, IoU per pair, one-to-one Hungarian
// matching maximising IoU, a match counts when IoU > iou_threshold.
struct LaneMatch {
  int true_positives = 0, false_positives = 0, false_negatives = 0;
};
// predicted, truth: polylines in pixels of the width x height canvas.
LaneMatch match_lanes(const std::vector<Polyline>& predicted, const std::vector<Polyline>& truth,
                      int width, int height, int line_width = 30, double iou_threshold = 0.5);
// F1 of summed counts (precision and recall of 0/0 count as 1).
double lane_f1(const LaneMatch& total);

}  // namespace toi::prep
