#pragma once
// The camera's motion frame to frame for the tracker's compensation (track/camera_motion.h,
// track.camera_motion): from the frames' background (prep::BackgroundMotion, BoT-SORT's global
// motion compensation) or from the ego car's yaw rate (OXTS, a CSV or the video: the horizontal
// shift a turn causes, which no public tracker uses).
#include <string>
#include <vector>

#include "data/types.h"
#include "infer/frame_source.h"
#include "prep/config.h"
#include "track/camera_motion.h"

namespace toi::infer {

// motions[f] maps frame f-1's pixels to frame f's (motions[0] and every frame pair without an
// estimate: identity), from the background outside each frame's `detections` (0-based frames).
// Reads the frames once and rewinds them; a progress bar on stderr when `progress`.
std::vector<track::CameraMotion> background_motions(FrameSource& frames, const std::vector<data::Detection>& detections,
                                                    const prep::EgoMotionConfig& config, bool progress);

// The focal length yaw motion uses: `focal_px` when > 0, else KITTI's (P_rect_02: 721.5377 px at
// 1242 px wide) scaled to `image_width`.
double focal_or_kitti(double focal_px, int image_width);

// motions[f]: the turn of frame f's yaw rate over one frame (track::yaw_motion).
std::vector<track::CameraMotion> yaw_motions(const std::vector<double>& yaw_rate_deg_s, double fps, double focal_px);

}  // namespace toi::infer
