// Preprocessing benchmarks and acceptance measurements (docs/prepare.md):
//   prep_bench [--synth=DIR] [--benchmark_out=FILE --benchmark_out_format=json] [...]
// Speed: frames per second of each optical-flow method and of the lane detector at 320x320,
// on ONE thread (cv::setNumThreads(1); the machine's other core is shared). Quality, with
// --synth=DIR (a `toi synth --flow` set): average endpoint error of each flow method against the
// true flow, at 320x320 (true flow resized and scaled by 320/width, 320/height), beside the
// zero-flow baseline (the EPE of predicting flow = 0 everywhere, i.e. the mean true flow
// magnitude), and the lane detector's CULane-style F1, precision and recall against the true
// lanes (30 px wide at the original frame size, IoU > 0.5, Hungarian matching) on all frames
// and on open-road frames (prep::is_open_road: not turning, no intersection in view).
// Quality figures are printed and attached to the JSON context.
#include <benchmark/benchmark.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <map>

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include "core/fs.h"
#include "prep/flow.h"
#include "prep/lane_eval.h"
#include "prep/lanes.h"
#include "prep/saliency.h"

namespace fs = std::filesystem;
using namespace toi;

namespace {

constexpr int kSize = 320;
std::string g_synth;  // --synth=DIR

std::string frame_name(int f, const char* ext) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%010d%s", f, ext);
  return buf;
}

std::string image_path(const std::string& drive, int f) {
  return g_synth + "/raw/2011_09_26/2011_09_26_drive_" + drive + "_sync/image_02/data/" + frame_name(f, ".png");
}

std::vector<std::string> synth_drives() {
  std::vector<std::string> out;
  if (g_synth.empty()) return out;
  for (const auto& e : fs::directory_iterator(g_synth + "/lanes")) out.push_back(e.path().filename().string());
  std::sort(out.begin(), out.end());
  return out;
}

int synth_frames(const std::string& drive) {
  int n = 0;
  while (file_exists(image_path(drive, n))) ++n;
  return n;
}

// Two consecutive frames at 320x320: from the synthetic set, else a shifted texture.
std::pair<cv::Mat, cv::Mat> frame_pair() {
  const auto drives = synth_drives();
  if (!drives.empty())
    return {prep::resize_frame(prep::read_rgb(image_path(drives[0], 10)), kSize),
            prep::resize_frame(prep::read_rgb(image_path(drives[0], 11)), kSize)};
  cv::Mat noise(kSize + 16, kSize + 16, CV_8UC3);
  cv::RNG(1).fill(noise, cv::RNG::UNIFORM, 0, 255);
  cv::GaussianBlur(noise, noise, cv::Size(0, 0), 2.0);
  return {noise(cv::Rect(8, 8, kSize, kSize)).clone(), noise(cv::Rect(5, 7, kSize, kSize)).clone()};
}

void BM_Flow(benchmark::State& state, const std::string& method) {
  prep::FlowConfig config;
  config.method = method;
  prep::FlowEstimator estimator(config, kSize);
  const auto [a, b] = frame_pair();
  for (auto _ : state) benchmark::DoNotOptimize(estimator.compute(a, b));
  state.SetItemsProcessed(state.iterations());  // items_per_second = FPS
}

// The flow figure M as the model gets it: flow + HSV encoding.
void BM_FlowImage(benchmark::State& state) {
  prep::FlowConfig config;
  prep::FlowEstimator estimator(config, kSize);
  const auto [a, b] = frame_pair();
  for (auto _ : state) benchmark::DoNotOptimize(estimator.compute_image(a, b));
  state.SetItemsProcessed(state.iterations());
}

void BM_LaneDetector(benchmark::State& state) {
  prep::LaneConfig config;
  prep::LaneDetector detector(config);
  std::vector<cv::Mat> frames;
  const auto drives = synth_drives();
  if (!drives.empty()) {
    for (int f = 0; f < 8; ++f) frames.push_back(prep::resize_frame(prep::read_rgb(image_path(drives[0], f)), kSize));
  } else {
    frames.push_back(frame_pair().first);
  }
  size_t i = 0;
  for (auto _ : state) benchmark::DoNotOptimize(detector.detect(frames[i++ % frames.size()]));
  state.SetItemsProcessed(state.iterations());
}

// Table 2's saliency rows (docs/baselines.md): one saliency map of an original-size frame
// (1242 x 375: the synthetic set's frame 10, else the texture) and the mean inside 5 boxes.
void BM_SaliencyFrame(benchmark::State& state, const std::string& method) {
  const auto drives = synth_drives();
  cv::Mat frame;
  if (!drives.empty()) {
    frame = prep::read_rgb(image_path(drives[0], 10));
  } else {
    cv::resize(frame_pair().first, frame, cv::Size(1242, 375));
  }
  const std::vector<data::Box> boxes(5, data::Box{500, 150, 620, 260});
  for (auto _ : state) benchmark::DoNotOptimize(prep::mean_in_boxes(prep::saliency_map(frame, method), boxes));
  state.SetItemsProcessed(state.iterations());
}

// ---- quality on the synthetic set ------------------------------------------------------

// EPE of each method, and of "zero" (flow = 0 everywhere: the baseline a method must beat).
std::map<std::string, double> flow_epe() {
  std::map<std::string, double> out;
  for (const std::string method : {"zero", "dis", "farneback", "tvl1"}) {
    prep::FlowConfig config;
    if (method != "zero") config.method = method;
    prep::FlowEstimator estimator(config, kSize);
    double sum = 0;
    int n = 0;
    for (const auto& drive : synth_drives()) {
      const int frames = synth_frames(drive);
      for (int f = 1; f < frames; f += 4) {
        const std::string flo = g_synth + "/flow/" + drive + "/" + frame_name(f, ".flo");
        if (!file_exists(flo)) continue;
        const cv::Mat truth_full = prep::read_flo(flo);
        cv::Mat truth;
        cv::resize(truth_full, truth, cv::Size(kSize, kSize), 0, 0, cv::INTER_AREA);
        std::vector<cv::Mat> ch;
        cv::split(truth, ch);
        ch[0] *= double(kSize) / truth_full.cols;
        ch[1] *= double(kSize) / truth_full.rows;
        cv::merge(ch, truth);
        const cv::Mat a = prep::resize_frame(prep::read_rgb(image_path(drive, f - 1)), kSize);
        const cv::Mat b = prep::resize_frame(prep::read_rgb(image_path(drive, f)), kSize);
        const cv::Mat flow = method == "zero" ? cv::Mat(cv::Mat::zeros(kSize, kSize, CV_32FC2)) : estimator.compute(a, b);
        sum += prep::average_endpoint_error(flow, truth);
        ++n;
      }
    }
    if (n > 0) out[method] = sum / n;
    std::printf("flow %-9s EPE %.3f px at %dx%d over %d frame pairs\n", method.c_str(), n ? sum / n : NAN,
                kSize, kSize, n);
  }
  return out;
}

}  // namespace

int main(int argc, char** argv) {
  std::vector<char*> args;
  for (int i = 0; i < argc; ++i) {
    const std::string a = argv[i];
    if (a.rfind("--synth=", 0) == 0) g_synth = a.substr(8);
    else args.push_back(argv[i]);
  }
  int n = int(args.size());
  cv::setNumThreads(1);  // one thread: the other core is shared
  benchmark::AddCustomContext("opencv_threads", "1");
  benchmark::AddCustomContext("frame_size", "320x320");
  benchmark::AddCustomContext("frames", g_synth.empty() ? "textured test image" : "toi synth set " + g_synth);
  if (!g_synth.empty()) {
    for (const auto& [method, epe] : flow_epe())
      benchmark::AddCustomContext("flow_epe_" + method, std::to_string(epe));
    const prep::LaneEvaluation lanes = prep::evaluate_lane_detector(g_synth, prep::LaneConfig{});
    auto report = [](const char* name, const prep::LaneMatch& m, int frames) {
      std::printf("lanes detector %-9s F1 %.3f precision %.3f recall %.3f (tp %d fp %d fn %d) over %d frames\n", name,
                  prep::lane_f1(m), prep::lane_precision(m), prep::lane_recall(m), m.true_positives,
                  m.false_positives, m.false_negatives, frames);
    };
    report("open road", lanes.open_road, lanes.open_road_frames);
    report("all", lanes.all, lanes.frames);
    std::printf("(30 px at the frame size, IoU > 0.5; open road: |yaw rate| <= 2.2 deg/s, every true lane from the "
                "bottom or side of the frame up to row 0.52)\n");
    benchmark::AddCustomContext("lane_f1_open_road", std::to_string(prep::lane_f1(lanes.open_road)));
    benchmark::AddCustomContext("lane_precision_open_road", std::to_string(prep::lane_precision(lanes.open_road)));
    benchmark::AddCustomContext("lane_recall_open_road", std::to_string(prep::lane_recall(lanes.open_road)));
    benchmark::AddCustomContext("lane_open_road_frames", std::to_string(lanes.open_road_frames));
    benchmark::AddCustomContext("lane_f1", std::to_string(prep::lane_f1(lanes.all)));
    benchmark::AddCustomContext("lane_precision", std::to_string(prep::lane_precision(lanes.all)));
    benchmark::AddCustomContext("lane_recall", std::to_string(prep::lane_recall(lanes.all)));
    benchmark::AddCustomContext("lane_frames", std::to_string(lanes.frames));
  }
  benchmark::RegisterBenchmark("BM_Flow/dis", BM_Flow, std::string("dis"))->Unit(benchmark::kMillisecond);
  benchmark::RegisterBenchmark("BM_Flow/farneback", BM_Flow, std::string("farneback"))->Unit(benchmark::kMillisecond);
  benchmark::RegisterBenchmark("BM_Flow/tvl1", BM_Flow, std::string("tvl1"))->Unit(benchmark::kMillisecond)->Iterations(5);
  benchmark::RegisterBenchmark("BM_FlowImage/dis", BM_FlowImage)->Unit(benchmark::kMillisecond);
  benchmark::RegisterBenchmark("BM_LaneDetector", BM_LaneDetector)->Unit(benchmark::kMillisecond);
  benchmark::RegisterBenchmark("BM_SaliencyFrame/spectral", BM_SaliencyFrame, std::string("spectral"))->Unit(benchmark::kMillisecond);
  benchmark::RegisterBenchmark("BM_SaliencyFrame/fine_grained", BM_SaliencyFrame, std::string("fine_grained"))
      ->Unit(benchmark::kMillisecond)->Iterations(5);
  benchmark::Initialize(&n, args.data());
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
}
