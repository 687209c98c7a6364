#include "infer/detect_frames.h"

#include <chrono>

#include "core/progress.h"
#include "detect/onnx_detector.h"

namespace toi::infer {

std::vector<data::Detection> detect_frames(FrameSource& frames, const std::string& model_path,
                                           const detect::DetectConfig& config, bool progress, double* ms_per_frame) {
  detect::OnnxDetector detector(model_path, config);
  const int n = frames.drive.num_frames;
  std::vector<data::Detection> detections;
  ProgressBar bar("detect " + frames.drive.id, n, "frames", progress);
  const auto start = std::chrono::steady_clock::now();
  frames.rewind();
  for (int f = 0; f < n; ++f) {
    for (auto& d : detector.detect(frames.read(f), f, detect::PixelOrder::kRgb)) detections.push_back(std::move(d));
    bar.advance();
  }
  bar.finish();
  frames.rewind();
  const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
  if (ms_per_frame) *ms_per_frame = n > 0 ? ms / n : 0.0;
  return detections;
}

}  // namespace toi::infer
