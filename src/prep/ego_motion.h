#pragma once
// The ego car's yaw rate estimated from its own video, for drives without an IMU (a dashcam):
// the rotation of the camera between consecutive frames from corners tracked on the static
// background, as a two-view relative pose.
//
// Per frame pair (t-1, t):
//   1. corners of frame t-1 (goodFeaturesToTrack), masked: the object boxes of frame t-1 grown
//      by ego.object_margin_px are left out (road users move on their own);
//   2. pyramidal Lucas-Kanade t-1 -> t, kept where tracking back t -> t-1 lands within
//      ego.forward_backward_px;
//   3. median corner motion below ego.still_px: the ego stands still, yaw 0;
//   4. else findEssentialMat (RANSAC, threshold ego.ransac_px + ego.ransac_per_motion x the
//      median motion: LK errors grow with the motion) + recoverPose with the intrinsics: R maps
//      camera t-1 coordinates to camera t (x right, y down, z ahead). A left turn by theta
//      rotates the static world to the right in the image: R = R_y(+theta), so
//      theta = atan2(R(0,2), R(2,2)) and the yaw rate is theta * fps (+ = left, as OXTS wu);
//   5. fewer than ego.min_inliers inliers: no estimate for the pair.
// Then per drive (smooth_yaw_rates): pairs without an estimate are interpolated linearly
// between their neighbours, frame 0 takes frame 1's value; pair (t-1, t) measures the rate at
// t - 1/2, so frame t takes the mean of its two pairs; and a centred moving average over
// ego.smooth_frames frames removes the frame-to-frame jitter.
#include <opencv2/core.hpp>

#include <optional>
#include <vector>

#include "data/types.h"
#include "prep/config.h"

namespace toi::prep {

// One frame pair's measurement.
struct YawMeasurement {
  std::optional<double> yaw_rate_deg_s;  // nullopt: too few inliers (interpolated later)
  int corners = 0;                       // corners tracked forward and back
  int inliers = 0;                       // RANSAC inliers of the essential matrix
  double median_motion_px = 0;           // median corner displacement
};

class YawFromVideo {
 public:
  // camera: intrinsics at the frames' resolution; fps: frames per second of the video.
  YawFromVideo(const data::CameraIntrinsics& camera, double fps, const EgoMotionConfig& config);

  // Pushes the next frame ([H, W] CV_8UC3 RGB) with the boxes of its moving objects (pixels),
  // and measures the rotation from the previous frame. The first frame returns no estimate.
  YawMeasurement push(const cv::Mat& rgb, const std::vector<data::Box>& objects);

 private:
  cv::Mat camera_;  // 3x3 K (CV_64F)
  double fps_;
  EgoMotionConfig config_;
  cv::Mat previous_gray_;
  cv::Mat previous_mask_;  // CV_8U: 255 where corners may be taken
};

// The background's image motion between consecutive frames as a partial affine map (rotation,
// uniform scale, translation: x_t = A x_{t-1} + b), for the tracker's camera-motion compensation
// (BoT-SORT's global motion compensation): steps 1-2 above (corners outside the object boxes,
// tracked forward and back), then estimateAffinePartial2D with RANSAC (ego.ransac_px +
// ego.ransac_per_motion x the median motion). Fewer than ego.min_inliers inliers, or a map whose
// scale leaves [0.8, 1.25]: no estimate (the tracker then assumes a still camera).
class BackgroundMotion {
 public:
  explicit BackgroundMotion(const EgoMotionConfig& config) : config_(config) {}
  // Pushes the next frame ([H, W] CV_8UC3 RGB) with its object boxes; returns the map from the
  // previous frame to this one (2 x 3, CV_64F), or nothing (the first frame, a failed estimate).
  std::optional<cv::Matx23d> push(const cv::Mat& rgb, const std::vector<data::Box>& objects);

 private:
  EgoMotionConfig config_;
  cv::Mat previous_gray_;
  cv::Mat previous_mask_;
};

// Per-frame yaw rates (deg/s) from the per-pair measurements of a whole drive
// (measurements[t] = pair (t-1, t); measurements[0] is the first frame's, without estimate).
// Throws toi::Error when no pair has an estimate (e.g. a featureless video).
std::vector<double> smooth_yaw_rates(const std::vector<YawMeasurement>& measurements, int smooth_frames);

// The driver's intention class of a yaw rate E (deg/s, + = left): +1 left (E > beta), -1 right
// (E < -beta), 0 straight (model::intention_class is the same rule on a tensor of clips).
int intention_class(double yaw_rate_deg_s, double beta);

// How well an estimate matches a reference (e.g. the drive's OXTS), frame by frame.
struct YawAgreement {
  int frames = 0;
  double mean_abs_error_deg_s = 0;  // mean |estimate - truth|
  double intention_agreement = 0;   // fraction of frames with the same left / straight / right class
                                    // (left: > beta, right: < -beta, else straight)
};
YawAgreement compare_yaw_rates(const std::vector<double>& estimate, const std::vector<double>& truth, double beta);

}  // namespace toi::prep
