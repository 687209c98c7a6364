#pragma once
// A KITTI raw drive folder as `toi predict` reads it: image_02/data/%010d.png numbered 0..n-1
// without gaps, and (optionally) oxts/data with one record a frame for the yaw rate E.
#include <string>

#include "data/types.h"

namespace toi::infer {

// Opens `drive_dir` (2011_09_26_drive_XXXX_sync, or any folder with image_02/data). Returns a
// data::Drive without rows: id (from the folder name, else the folder name itself), raw_dir,
// num_frames, yaw_rate_deg_s (one per frame), image_width/height (of frame 0).
// Throws toi::Error naming the folder when it has no frames, when frames are missing in the
// middle ("frame 0000000007.png is missing (found 0..4, 8..20)"), or when OXTS records are fewer
// than the frames. Without an oxts/ folder the yaw rate is 0 (straight) at every frame and
// `*has_oxts` (optional) is set to false.
data::Drive open_drive_folder(const std::string& drive_dir, bool* has_oxts = nullptr);

}  // namespace toi::infer
