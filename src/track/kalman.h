#pragma once
// The constant-velocity Kalman filter of one track (SORT / ByteTrack): state
// x = [cx, cy, a, h, vcx, vcy, va, vh] (box centre, aspect w/h, height, and their velocities per
// frame), measurement z = [cx, cy, a, h]. Noise scales with the box height, as ByteTrack's
// (by default std of position 1/20 of the height, of velocity 1/160; KalmanNoise), so a near box and a far one are
// equally sure of themselves relative to their size. Standard library only.
#include <array>

#include "data/types.h"

namespace toi::track {

using Vec4 = std::array<double, 4>;
using Vec8 = std::array<double, 8>;
using Mat8 = std::array<std::array<double, 8>, 8>;

// The filter's noise, as fractions of the box height. The defaults are ByteTrack's per-frame
// weights; `scaled_to` turns weights that hold at one frame rate into those of another.
struct KalmanNoise {
  double position = 1.0 / 20;     // process std of the position part per frame (ByteTrack's _std_weight_position)
  double velocity = 1.0 / 160;    // process std of the velocity part per frame (_std_weight_velocity)
  double measurement = 1.0 / 20;  // std of a measured box's centre and height
  double aspect = 1e-2;           // process std of the aspect w / h per frame (absolute, ByteTrack's)
  double aspect_velocity = 1e-5;  // process std of the aspect's velocity per frame
  double aspect_measurement = 1e-1;  // std of a measured box's aspect
  double initial_velocity = 10.0 / 160;  // a new track's velocity std (per frame)

  // The weights at `fps` of ones that hold at `reference_fps`, for a constant-velocity model
  // driven by white-noise acceleration: a frame of dt = 1 / fps adds a velocity variance
  // proportional to dt (so dt^3 in per-frame units, std x (reference_fps / fps)^1.5) and the
  // same power to the position; a new track's velocity std, in per-frame units, scales with dt.
  // Over one second the velocity uncertainty grows the same at any rate. The aspect's process
  // noise scales as the position's. The measurement noise is the detector's and does not change.
  KalmanNoise scaled_to(double fps, double reference_fps) const;
};

struct KalmanState {
  Vec8 mean{};        // x
  Mat8 covariance{};  // P
};

// [cx, cy, w / h, h] of a box, and back.
Vec4 box_to_measurement(const data::Box& box);
data::Box measurement_to_box(const Vec4& z);
// The box of the state's position part.
data::Box state_box(const KalmanState& state);

// A new track's state from its first box: zero velocity, wide velocity uncertainty.
KalmanState kalman_initiate(const data::Box& box, const KalmanNoise& noise = {});
// One frame ahead: x <- F x, P <- F P F^T + Q.
void kalman_predict(KalmanState& state, const KalmanNoise& noise = {});
// Corrects the state with a measured box: the standard Kalman update over z = H x + r.
void kalman_update(KalmanState& state, const data::Box& box, const KalmanNoise& noise = {});

}  // namespace toi::track
