#pragma once
// Scoring the built-in lane detector against true lanes: drives in KITTI raw layout (frames and
// OXTS) with CULane truth beside them, as `toi synth` writes them. Used by prep_bench and the
// lane tests. "Open road" frames are the straight and gently curved road the classical detector
// is meant for: see is_open_road.
#include <string>
#include <vector>

#include "prep/config.h"
#include "prep/lanes.h"

namespace toi::prep {

// Open road: the ego is not turning and no intersection (crosswalk, stop line, cross road) is
// in the detector's view ahead or just behind. Judged from the true lanes, which `toi synth`
// ends where the paint ends before an intersection, and from the OXTS yaw rate.
struct OpenRoadCriteria {
  double max_yaw_rate_deg_s = 2.2;  // |wu| at most this (the paper's beta): straight or a gentle
                                    // curve (radius > ~250 m at 10 m/s), not a turn
  double far_row = 0.52;            // every true lane reaches up to this normalised row (the
                                    // detector's roi_top; ~54 m ahead on KITTI's camera)
  double edge_px = 15;              // ... and starts within this many pixels of the bottom or a
                                    // side of the frame (no intersection just behind the ego)
};

// truth: lanes in pixels of a width x height frame.
bool is_open_road(const std::vector<Polyline>& truth, double yaw_rate_deg_s, int width, int height,
                  const OpenRoadCriteria& criteria = {});

struct LaneEvaluation {
  LaneMatch all, open_road;  // summed over frames
  int frames = 0, open_road_frames = 0;
};
double lane_precision(const LaneMatch& total);  // 0/0 counts as 1
double lane_recall(const LaneMatch& total);

void add_match(LaneMatch& total, const LaneMatch& frame);

// Runs a LaneDetector (config) over every frame of every drive of `set_dir` in order (one
// detector per drive) and scores it with match_lanes (30 px at the frame size, IoU > 0.5):
//   set_dir/lanes/XXXX/%010d.lines.txt                            true lanes (one folder a drive)
//   set_dir/raw/*/*_drive_XXXX_sync/image_02/data/%010d.png       frames
//   set_dir/raw/*/*_drive_XXXX_sync/oxts/data/%010d.txt           yaw rate (open road)
// A frame without its true-lane file ends the drive. Throws toi::Error naming a missing folder.
LaneEvaluation evaluate_lane_detector(const std::string& set_dir, const LaneConfig& config,
                                      const OpenRoadCriteria& criteria = {});

}  // namespace toi::prep
