#pragma once
// Config of the online multi-object tracker (`toi track`, `toi predict --detections`): ByteTrack's
// two-stage association (Zhang et al., ECCV 2022) over a constant-velocity Kalman filter per
// track. The defaults were chosen on MOT15 KITTI-17 and ETH-Sunnyday (public detections) together
// with the simulated detections of synthetic training drives (docs/tracking.md: the grid, the
// figures, and the drives that check them).
#include <string>

#include "core/config_fields.h"

namespace toi::track {

struct TrackConfig {
  double high_score = 0.4;     // detections >= this enter the first association
  double low_score = 0.1;      // [low_score, high_score): the second association only; below: dropped
  double new_track_score = 0.4;  // an unmatched high detection starts a track when >= this
  double match_iou = 0.3;      // first association: a pair needs IoU >= this
  double low_match_iou = 0.3;  // second association (low-score detections): IoU >= this
  double tentative_match_iou = 0.3;  // a tentative track vs the high detections left over
  int min_hits = 4;            // a new track is confirmed (reported) after this many frames with a hit
  int max_lost = 30;           // frames a confirmed track survives without a hit before it ends
  bool fuse_score = true;      // association cost 1 - IoU x score (ByteTrack's MOT17 setting)
  std::string report_box = "detection";  // detection (the matched box) | filtered (the Kalman state)
  bool class_aware = true;     // a track never takes a detection of another type (when both have one)
  // The camera's own motion, compensated before each frame's association where the frames are
  // given (track/camera_motion.h): none | frames (the background's affine motion, BoT-SORT's) |
  // yaw (the ego car's yaw rate as the horizontal shift it causes).
  std::string camera_motion = "none";
  double focal_px = 0;         // yaw: the lens's focal length in pixels; 0: KITTI's (721.5 at 1242 px wide)

  template <class V>
  void visit(V& v) {
    v.field("high_score", high_score, "detections with score >= this enter the first association");
    v.field("low_score", low_score, "scores in [low_score, high_score) only in the second association; lower dropped");
    v.field("new_track_score", new_track_score, "an unmatched high detection starts a track when its score >= this");
    v.field("match_iou", match_iou, "first association: a track-detection pair needs IoU >= this");
    v.field("low_match_iou", low_match_iou, "second association (low-score detections): IoU >= this");
    v.field("tentative_match_iou", tentative_match_iou, "tentative tracks vs the high detections left over: IoU >= this");
    v.field("min_hits", min_hits, "frames with a hit before a new track is confirmed and reported");
    v.field("max_lost", max_lost, "frames a confirmed track survives unmatched before it ends");
    v.field("fuse_score", fuse_score, "first association cost 1 - IoU x score instead of 1 - IoU");
    v.choice("report_box", report_box, {"filtered", "detection"},
             "box reported for a matched track: the Kalman state after the update, or the detection itself");
    v.field("class_aware", class_aware, "a track never takes a detection of another type (when both have one)");
    v.choice("camera_motion", camera_motion, {"none", "frames", "yaw"},
             "camera motion compensated before association where frames are given: none, frames (background "
             "affine motion, BoT-SORT's), yaw (the ego yaw rate's horizontal image shift)");
    v.field("focal_px", focal_px, "camera_motion=yaw: focal length in pixels (0: KITTI's, scaled to the frame width)");
  }
};

}  // namespace toi::track
