#pragma once
// The detections of a drive's frames: an ONNX detector (detect/onnx_detector.h) run over every
// frame in order, for `toi detect`, `toi track --detector` and `toi predict --detector`.
#include <string>
#include <vector>

#include "data/types.h"
#include "detect/config.h"
#include "infer/frame_source.h"

namespace toi::infer {

// Runs the detector at `model_path` over frames 0 .. num_frames - 1 of `frames` (RGB, as the
// network wants), then rewinds `frames` so that it can be read again. A progress bar on stderr
// when `progress`; `ms_per_frame` (optional) receives the mean wall time per frame.
std::vector<data::Detection> detect_frames(FrameSource& frames, const std::string& model_path,
                                           const detect::DetectConfig& config, bool progress,
                                           double* ms_per_frame = nullptr);

}  // namespace toi::infer
