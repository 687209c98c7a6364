#pragma once
// KITTI raw OXTS records and timestamps of the ego motion (see KITTI's oxts/dataformat.txt).
#include <string>

#include "synth/random.h"
#include "synth/sim.h"

namespace toi::synth {

// One oxts/data/%010d.txt line: 30 values, consistent with the ego state: lat/lon from the
// position (local tangent plane around Karlsruhe), yaw = heading, velocities, accelerations
// (with gravity on the up axis, as the real unit reports), angular rates (wu = yaw rate, rad/s),
// small sensor noise from `noise`, and the GPS status fields.
std::string format_oxts(const EgoState& ego, Rng& noise);

// `YYYY-MM-DD HH:MM:SS.fffffffff` for `seconds` after midnight of 2011-09-26.
std::string format_timestamp(double seconds);

}  // namespace toi::synth
