#pragma once
// The camera's own motion between two frames as the image sees it, and what it does to a track:
// a partial affine map (rotation, uniform scale, translation) from the previous frame's pixels to
// this frame's, as BoT-SORT estimates it from the background (infer/camera_motion.h: sparse
// optical flow outside the detections), or the horizontal shift the ego car's yaw rate causes.
// Applied to every track's Kalman state before association, so that a pan or a turn of the
// camera does not read as every object moving at once. Standard library only.
#include "track/kalman.h"

namespace toi::track {

// x' = a11 x + a12 y + tx, y' = a21 x + a22 y + ty (previous frame -> this frame, pixels).
struct CameraMotion {
  double a11 = 1, a12 = 0, tx = 0;
  double a21 = 0, a22 = 1, ty = 0;
  bool identity() const { return a11 == 1 && a12 == 0 && tx == 0 && a21 == 0 && a22 == 1 && ty == 0; }
};

// The image motion of a camera that turns by yaw_rate_deg_s (+ = left) for 1 / fps seconds,
// seen through a lens of focal length focal_px: the scene moves right by focal x tan(angle)
// (the small-angle, distant-scene approximation; translation of the car is not in it).
CameraMotion yaw_motion(double yaw_rate_deg_s, double fps, double focal_px);

// Moves a track's state by the camera motion: the box centre and its velocity through the map
// (the velocity by its linear part), the height and its velocity scaled by the map's scale
// sqrt(|det|), the aspect kept; the covariance transformed alike (P <- M P M^T).
void warp_state(KalmanState& state, const CameraMotion& motion);
// A box through the map: its centre mapped, its width and height scaled by sqrt(|det|).
data::Box warp_box(const data::Box& box, const CameraMotion& motion);

}  // namespace toi::track
