#include "infer/detect_frames.h"

#include <spdlog/spdlog.h>

#include <chrono>

#include "core/progress.h"
#include "detect/onnx_detector.h"

namespace toi::infer {

std::string no_detection_warning(const detect::OnnxDetector& detector, int frames) {
  const detect::DetectConfig& c = detector.config();
  return "detect: " + detector.model_path() + " found no road user in any of the " + std::to_string(frames) +
         " frames. Likely causes: detect.input_size (" + std::to_string(c.input_size) +
         ") is not the export's imgsz; the output was read as " + c.layout +
         " (detect.layout) but the network is another family, whose preprocessing differs; detect.score_threshold (" +
         std::to_string(c.score_threshold) + ") too high; detect.classes without the road users present";
}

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
  if (detections.empty() && n > 0) spdlog::warn("{}", no_detection_warning(detector, n));
  const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
  if (ms_per_frame) *ms_per_frame = n > 0 ? ms / n : 0.0;
  return detections;
}

}  // namespace toi::infer
