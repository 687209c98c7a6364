#pragma once
// `toi predict` with a box-level baseline (model.kind != importance_net, run/box_scoring.h):
// every frame of the drive that has boxes becomes the clip of the T frames ending at it (the
// same data::build_clip as training, over the boxes file's tracks; a clip only holds boxes of
// frames up to its end, so no future box is used) and the run's baseline scores its objects.
#include <map>
#include <optional>
#include <string>

#include "config/experiment.h"
#include "eval/score_calibration.h"
#include "infer/boxes_file.h"
#include "infer/prediction.h"

namespace toi::infer {

// frame -> its result (frames without boxes are absent). yaw_rate_deg_s: per frame of the drive
// (its OXTS), or empty (E = 0). The scores are smoothed (model.smooth), then mapped by the run's
// `calibration` (run/run_scoring.h: open_calibration; nullopt: none).
std::map<int, FrameResult> box_baseline_frames(const ExperimentConfig& config,
                                               const std::string& run_dir, const data::Drive& drive,
                                               const BoxesFile& boxes,
                                               const std::optional<eval::ScoreCalibration>& calibration);

}  // namespace toi::infer
