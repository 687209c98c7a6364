#pragma once
// The constant-velocity Kalman filter of one track (SORT / ByteTrack): state
// x = [cx, cy, a, h, vcx, vcy, va, vh] (box centre, aspect w/h, height, and their velocities per
// frame), measurement z = [cx, cy, a, h]. Noise scales with the box height, as ByteTrack's
// (std of position 1/20 of the height, of velocity 1/160), so a near box and a far one are
// equally sure of themselves relative to their size. Standard library only.
#include <array>

#include "data/types.h"

namespace toi::track {

using Vec4 = std::array<double, 4>;
using Vec8 = std::array<double, 8>;
using Mat8 = std::array<std::array<double, 8>, 8>;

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
KalmanState kalman_initiate(const data::Box& box);
// One frame ahead: x <- F x, P <- F P F^T + Q.
void kalman_predict(KalmanState& state);
// Corrects the state with a measured box: the standard Kalman update over z = H x + r.
void kalman_update(KalmanState& state, const data::Box& box);

}  // namespace toi::track
