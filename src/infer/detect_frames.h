#pragma once
// The detections of a drive's frames: an ONNX detector (detect/onnx_detector.h) run over every
// frame in order, for `toi detect`, `toi track --detector` and `toi predict --detector`.
#include <string>
#include <vector>

#include "data/types.h"
#include "detect/config.h"
#include "detect/onnx_detector.h"
#include "infer/frame_source.h"

namespace toi::infer {

// Runs the detector at `model_path` over frames 0 .. num_frames - 1 of `frames` (RGB, as the
// network wants), then rewinds `frames` so that it can be read again. A progress bar on stderr
// when `progress`; `ms_per_frame` (optional) receives the mean wall time per frame. A run with no
// detection in any frame logs no_detection_warning.
std::vector<data::Detection> detect_frames(FrameSource& frames, const std::string& model_path,
                                           const detect::DetectConfig& config, bool progress,
                                           double* ms_per_frame = nullptr);

// The warning of a run that found nothing in `frames` frames: the model, the resolved layout,
// and the settings that usually cause it.
std::string no_detection_warning(const detect::OnnxDetector& detector, int frames);

}  // namespace toi::infer
