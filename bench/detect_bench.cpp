// Speed of the ONNX detector front end and of `toi predict --detector` end to end, on the real
// YOLOX-Nano export and the real KITTI frames of ../shared/data (skipped where it is absent):
//   detect_bench --benchmark_repetitions=3 --benchmark_out=detect.json --benchmark_out_format=json
//   BM_DetectFrame/416         one frame through letterbox, forward (OpenCV DNN, 2 threads), decode,
//                              NMS: a 497 x 150 frame (the shared one) and a 1242 x 375 one
//   BM_PredictWithDetector     run_predict over the drive's 6 frames with the detector, the tracker
//                              and configs/tiny.yaml's network (random weights): ms per frame,
//                              model loading included (the command's own cost)
#include <benchmark/benchmark.h>

#include <opencv2/core/utility.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <chrono>
#include <filesystem>

#include "bench_context.h"
#include "config/experiment.h"
#include "detect/onnx_detector.h"
#include "infer/predict.h"

namespace toi::detect {
namespace {

const std::string kShared = TOI_SHARED_DATA_DIR;
const std::string kModel = kShared + "/models/yolox_nano.onnx";
const std::string kDrive = kShared + "/kitti/raw/2011_09_26/2011_09_26_drive_0001_sync";

bool have_data(benchmark::State& state) {
  if (std::filesystem::exists(kModel) && std::filesystem::is_directory(kDrive)) return true;
  state.SkipWithError(("real data absent: " + kShared).c_str());
  return false;
}

// arg 0: frame width (497: the shared frame; 1242: KITTI's full size, the frame upscaled).
void BM_DetectFrame(benchmark::State& state) {
  if (!have_data(state)) return;
  cv::setNumThreads(2);
  DetectConfig config;
  config.input_size = 416;
  OnnxDetector detector(kModel, config);
  cv::Mat frame = cv::imread(kDrive + "/image_02/data/0000000000.png", cv::IMREAD_COLOR);
  if (state.range(0) != frame.cols) cv::resize(frame, frame, cv::Size(1242, 375), 0, 0, cv::INTER_LINEAR);
  for (int i = 0; i < 2; ++i) detector.detect(frame, 0);  // warm-up
  size_t found = 0;
  for (auto _ : state) found = detector.detect(frame, 0).size();
  state.counters["detections"] = static_cast<double>(found);
  state.counters["frames_per_s"] = benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_DetectFrame)->ArgName("width")->Arg(497)->Arg(1242)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_PredictWithDetector(benchmark::State& state) {
  if (!have_data(state)) return;
  ExperimentConfig config = load_config(std::string(TOI_SOURCE_DIR) + "/configs/tiny.yaml");
  config.detect.input_size = 416;
  config.model.use_semantics = false;  // no semantic maps for these frames
  infer::PredictRequest request;
  request.drive_dir = kDrive;
  request.detector_model = kModel;
  request.progress = false;
  double ms_per_frame = 0;
  for (auto _ : state) {
    const auto start = std::chrono::steady_clock::now();
    const infer::PredictSummary s = infer::run_predict("", config, {}, request);
    ms_per_frame = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count() /
                   std::max(1, s.frames);
  }
  state.counters["ms_per_frame"] = ms_per_frame;
}
BENCHMARK(BM_PredictWithDetector)->Unit(benchmark::kMillisecond)->UseRealTime()->Iterations(3);

}  // namespace
}  // namespace toi::detect

int main(int argc, char** argv) { return toi::bench::run_benchmarks(argc, argv); }
