#pragma once
// Drives and clips: a drive = KITTI raw folder (optional) + its annotation file; a clip = T
// frames ending at an annotated frame (DESIGN.md "Data").
#include <string>
#include <vector>

#include "data/config.h"
#include "data/types.h"

namespace toi::data {

// Loads every drive of an annotation folder (TOI: XXXX.txt; Ohn-Bar: S1..S18 subject folders,
// per config.format). `raw_root` (may be empty) holds 2011_09_26/2011_09_26_drive_XXXX_sync;
// when present, frames are counted from image_02/data and yaw rates read from oxts/data.
std::vector<Drive> load_drives(const std::string& annotations_dir, const std::string& raw_root,
                               const DataConfig& config);

// The clip ending at `end_frame` of `drive` (T = config.clip_length). Boxes at earlier frames
// come from the same obj_id, held nearest in time where the track has none; frames before the
// drive's start repeat frame 0; E = yaw rate at the first frame of the clip; degenerate boxes
// clamped to config.min_box_px or skipped (counted) per config.degenerate.
Clip build_clip(const Drive& drive, int end_frame, const DataConfig& config);

// One clip per annotated frame of the drive.
std::vector<Clip> build_clips(const Drive& drive, const DataConfig& config);

}  // namespace toi::data
