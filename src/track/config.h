#pragma once
// Config of the online multi-object tracker (`toi track`, `toi predict --detections`): ByteTrack's
// two-stage association (Zhang et al., ECCV 2022) over a constant-velocity Kalman filter per
// track, with OC-SORT's observation-centric steps (Cao et al., CVPR 2023) as options. The defaults
// were chosen by leave-one-sequence-out over six MOT15 sequences (public detections) and checked on
// the simulated detections of synthetic drives (docs/tracking.md: the grid, the figures, and the
// command that reproduces them).
#include <string>

#include "core/config_fields.h"

namespace toi::track {

struct TrackConfig {
  double high_score = 0.4;     // detections >= this enter the first association
  double low_score = 0.1;      // [low_score, high_score): the second association only; below: dropped
  double new_track_score = 0.6;  // an unmatched high detection starts a track when >= this
  double match_iou = 0.3;      // first association: a pair needs IoU >= this
  double low_match_iou = 0.3;  // second association (low-score detections): IoU >= this
  double tentative_match_iou = 0.3;  // a tentative track vs the high detections left over
  int min_hits = 3;            // a new track is confirmed (reported) after this many frames with a hit
  int refind_hits = 1;         // a lost track matched again is reported from its refind_hits-th hit in a row
  int max_lost = 30;           // frames a confirmed track survives unmatched (when max_lost_s <= 0)
  double max_lost_s = 0.7;     // seconds a confirmed track survives unmatched (x fps, rounded); <= 0: max_lost
  double fps = 0;              // the stream's frame rate; <= 0: toi track's --fps / seqinfo.ini / its frames' rate, else 10
  bool oc_reupdate = false;    // OC-SORT ORU: a track found again re-runs its filter over the gap
  bool oc_recovery = false;    // OC-SORT OCR: unmatched tracks' last observed box vs the high dets left
  double oc_direction_weight = 0.2;  // OC-SORT OCM: weight of the motion-direction term in the first association
  int oc_direction_delta = 3;  // OCM: a track's direction is from its observation this many frames back
  double report_score = 0;     // a matched track is reported only when its detection's score >= this
  double report_quantile = 0.2;  // ... and only when it is >= this quantile of the stream's detection scores so far
  double report_keep_quantile = 0;  // a track whose earlier matches score this quantile on average is always reported
  double report_always_score = 0.9;  // the report threshold never exceeds this: a match scoring >= it is reported; 0: off
  double measurement_noise = 1;  // x ByteTrack's measurement std (1/20 of the box height); < 1 trusts boxes more
  double aspect_noise = 0.1;   // the Kalman filter's process std of the box aspect w/h per frame (ByteTrack's 0.01)
  double aspect_measurement_noise = 1e-1;  // its measurement std of the aspect (ByteTrack's)
  double noise_fps = 0;        // > 0: the Kalman weights hold at this frame rate and scale per second; 0: per frame
  bool fuse_score = true;      // association cost 1 - IoU x score (ByteTrack's MOT17 setting)
  std::string report_box = "filtered";  // filtered (the Kalman state) | detection (the matched box)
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
    v.field("refind_hits", refind_hits,
            "a lost track matched again keeps its id but is reported only from its refind_hits-th frame with a "
            "hit in a row (1: at once); filters flickering false positives a lost track picks up");
    v.field("max_lost", max_lost, "frames a confirmed track survives unmatched before it ends (used when max_lost_s <= 0)");
    v.field("max_lost_s", max_lost_s,
            "seconds a confirmed track survives unmatched (round(max_lost_s x fps) frames); <= 0: track.max_lost frames");
    v.field("fps", fps,
            "frame rate of the stream (toi track's --fps overrides it); <= 0: toi track reads the seqinfo.ini beside a MOT "
            "<seq>/det/det.txt, else the rate of the frames of --video / --raw, else 10");
    v.field("oc_reupdate", oc_reupdate,
            "OC-SORT observation-centric re-update: a lost track matched again re-runs its Kalman filter over the gap "
            "on boxes interpolated between its last observation and the new one");
    v.field("oc_recovery", oc_recovery,
            "OC-SORT observation-centric recovery: confirmed tracks still unmatched vs the high detections left, by "
            "IoU (>= match_iou) with the track's last observed box instead of its prediction");
    v.field("oc_direction_weight", oc_direction_weight,
            "OC-SORT observation-centric momentum: first-association cost minus weight x score x (pi/2 - angle) / pi, "
            "angle between the track's observed direction and the direction to the detection; 0: off");
    v.field("oc_direction_delta", oc_direction_delta,
            "frames back of the observation a track's direction (oc_direction_weight) is measured from");
    v.field("report_score", report_score,
            "a matched track is reported in a frame only when the matched detection's score >= this (the track lives "
            "on either way); in the detector's score scale; 0: no absolute floor (track.report_quantile still applies)");
    v.field("report_quantile", report_quantile,
            "a matched track is reported only when the detection's score is at or above this quantile of all the "
            "detection scores seen so far in the stream (this frame's included; bins of 0.001); in [0, 1), 0: off. "
            "Unlike report_score it needs no knowledge of the detector's score scale");
    v.field("report_keep_quantile", report_keep_quantile,
            "a track whose earlier matches scored on average at or above this quantile of the stream's scores is "
            "reported even when this frame's score is below the report threshold (a confident track's low score is an "
            "occlusion, not a false box); in [0, 1), 0: off");
    v.field("report_always_score", report_always_score,
            "a match whose detection scores at or above this is always reported, whatever track.report_score and "
            "track.report_quantile say: on a stream of confident detections the quantile would otherwise hide "
            "confident boxes. It can only report more; on a detector whose scores stay below it, it does nothing. "
            "In the detector's score scale, (0, 1]; 0: off");
    v.field("measurement_noise", measurement_noise,
            "multiplier of the Kalman filter's measurement std (ByteTrack's: 1/20 of the box height); below 1 the "
            "filtered box follows the detections more closely");
    v.field("aspect_noise", aspect_noise,
            "Kalman process std of the box aspect w/h per frame (ByteTrack's 0.01); larger lets the filtered box follow "
            "a walker's changing width");
    v.field("aspect_measurement_noise", aspect_measurement_noise,
            "Kalman measurement std of a detected box's aspect w/h (ByteTrack's 0.1)");
    v.field("noise_fps", noise_fps,
            "frame rate at which the Kalman process noise weights (ByteTrack's) hold; at another rate they scale as "
            "white-noise acceleration does (std x (noise_fps / fps)^1.5), so the noise is per second; 0: per frame at "
            "any rate");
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
