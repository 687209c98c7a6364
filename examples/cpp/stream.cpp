// Streams frames through a trained toi run, one at a time, as a driver-assistance loop would:
// loads RUN (a `toi train` folder of the network), then pushes FRAMES synthetic frames (a
// textured road, three tracked cars moving across it, the ego car turning left then right) and
// prints each frame's most important object and the mean time per frame.
//   toi_stream RUN [FRAMES]
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <stdexcept>
#include <string>

#include "infer/run.h"
#include "infer/streaming_estimator.h"

namespace {

constexpr int kWidth = 416, kHeight = 128;

// Frame f: a gradient road with noise, three boxes that move, one leaving halfway.
toi::infer::StreamFrame make_frame(int f, const cv::Mat& texture) {
  toi::infer::StreamFrame frame;
  frame.rgb = texture.clone();
  auto box = [](float x, float y, float w, float h) { return toi::data::Box{x, y, x + w, y + h}; };
  frame.objects.push_back({1, box(40.0f + 3 * f, 60, 60, 40), -1});
  frame.objects.push_back({2, box(300.0f - 2 * f, 50, 40, 30), -1});
  if (f < 20) frame.objects.push_back({3, box(200, 70.0f - f, 30, 25), -1});
  for (const auto& o : frame.objects)
    cv::rectangle(frame.rgb, cv::Point(int(o.box.x1), int(o.box.y1)), cv::Point(int(o.box.x2), int(o.box.y2)),
                  cv::Scalar(40 * o.track_id, 80, 200), cv::FILLED);
  frame.yaw_rate_deg_s = 15.0 * std::sin(f / 6.0);  // turning left, then right
  return frame;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2) {
    std::fprintf(stderr, "usage: %s RUN [FRAMES]\n  RUN: a `toi train` folder of the network\n", argv[0]);
    return 2;
  }
  const int frames = argc > 2 ? std::atoi(argv[2]) : 30;
  try {
    toi::infer::LoadedModel model = toi::infer::load_model(argv[1], {});
    if (!model.net) throw std::runtime_error(model.config.model.kind + " has no network to stream");
    toi::infer::StreamingEstimator estimator(model.net, model.config.data, model.config.prep, model.config.infer);
    cv::Mat texture(kHeight, kWidth, CV_8UC3);
    cv::randu(texture, cv::Scalar::all(60), cv::Scalar::all(140));
    const int s = model.config.model.input_size;
    const cv::Mat semantic(s, s, CV_8UC3, cv::Scalar(128, 64, 128));  // all road
    double total_ms = 0;
    for (int f = 0; f < frames; ++f) {
      toi::infer::StreamFrame frame = make_frame(f, texture);
      if (estimator.needs_semantic()) frame.semantic = semantic;
      const auto start = std::chrono::steady_clock::now();
      const toi::infer::FrameResult result = estimator.push(frame);
      total_ms += std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
      const toi::infer::ObjectScore* top = nullptr;
      for (const auto& o : result.objects)
        if (!top || o.score > top->score) top = &o;
      std::printf("frame %3d  intention %-8s  %zu objects  most important: track %d (%.3f)\n", f,
                  toi::infer::intention_name(result.intention).c_str(), result.objects.size(),
                  top ? top->track_id : -1, top ? top->score : 0.0f);
    }
    std::printf("streamed %d frames with %s, %.1f ms a frame\n", frames, argv[1], total_ms / std::max(1, frames));
  } catch (const std::exception& e) {
    std::fprintf(stderr, "toi_stream: %s\n", e.what());
    return 1;
  }
  return 0;
}
