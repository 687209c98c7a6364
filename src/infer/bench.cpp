#include "infer/bench.h"

#include "infer/streaming_estimator.h"

#include <nlohmann/json.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <deque>

#include "core/error.h"
#include "core/progress.h"
#include "data/dataset.h"
#include "prep/semantic.h"
#include "train/batch_builder.h"

namespace toi::infer {

namespace {

using Clock = std::chrono::steady_clock;

// A synthetic drive at the original size: a textured scene panning slowly (so that the flow is
// not trivial), a grey road with white lane markings, and N coloured boxes moving across it.
class SyntheticStream {
 public:
  SyntheticStream(int width, int height, int objects, int input_size)
      : width_(width), height_(height), objects_(objects), size_(input_size) {
    cv::Mat noise(height, width + 600, CV_8UC3);
    cv::RNG rng(7);
    rng.fill(noise, cv::RNG::UNIFORM, 0, 255);
    cv::GaussianBlur(noise, texture_, cv::Size(0, 0), 4.0);
  }

  cv::Mat rgb(int f) const {
    cv::Mat img = texture_(cv::Rect((f * 5) % 600, 0, width_, height_)).clone();
    const int horizon = height_ / 2;
    std::vector<cv::Point> road{{width_ / 2 - 40, horizon}, {width_ / 2 + 40, horizon}, {width_, height_}, {0, height_}};
    cv::fillConvexPoly(img, road, cv::Scalar(90, 90, 90));
    for (double x : {0.2, 0.5, 0.8})
      cv::line(img, {width_ / 2 + static_cast<int>((x - 0.5) * 80), horizon},
               {static_cast<int>(x * width_), height_}, cv::Scalar(250, 250, 250), 6);
    for (const auto& b : boxes(f))
      cv::rectangle(img, cv::Rect(cv::Point(b.box.x1, b.box.y1), cv::Point(b.box.x2, b.box.y2)),
                    cv::Scalar(40 * b.track_id % 255, 200, 255 - 20 * b.track_id % 255), cv::FILLED);
    return img;
  }

  std::vector<TrackedBox> boxes(int f) const {
    std::vector<TrackedBox> out;
    for (int i = 0; i < objects_; ++i) {
      const float w = 40 + 12 * (i % 5), h = 30 + 8 * (i % 4);
      const float x = std::fmod(60.0f + 110.0f * i + (2.0f + i % 3) * f, static_cast<float>(width_ - w - 1));
      const float y = height_ * 0.45f + 15.0f * (i % 6);
      out.push_back({i + 1, {x, y, x + w, y + h}, -1});
    }
    return out;
  }

  // G: [S, S] palette image (road / building / car train ids).
  cv::Mat semantic(int f) const {
    cv::Mat ids(height_, width_, CV_8UC1, cv::Scalar(2));  // building
    cv::rectangle(ids, cv::Rect(0, height_ / 2, width_, height_ - height_ / 2), cv::Scalar(0), cv::FILLED);  // road
    for (const auto& b : boxes(f))
      cv::rectangle(ids, cv::Rect(cv::Point(b.box.x1, b.box.y1), cv::Point(b.box.x2, b.box.y2)), cv::Scalar(13),
                    cv::FILLED);  // car
    cv::Mat coloured = prep::colour_labels(ids, "synthetic"), out;
    cv::resize(coloured, out, cv::Size(size_, size_), 0, 0, cv::INTER_NEAREST);
    return out;
  }

 private:
  int width_, height_, objects_, size_;
  cv::Mat texture_;
};

double elapsed_ms(Clock::time_point start) {
  return std::chrono::duration<double, std::milli>(Clock::now() - start).count();
}

}  // namespace

Spread spread_of(std::vector<double> v) {
  Spread s;
  s.count = static_cast<int>(v.size());
  if (v.empty()) return s;
  std::sort(v.begin(), v.end());
  auto quantile = [&](double q) {
    const double pos = q * (v.size() - 1);
    const size_t lo = static_cast<size_t>(std::floor(pos)), hi = std::min(lo + 1, v.size() - 1);
    return v[lo] + (pos - lo) * (v[hi] - v[lo]);
  };
  s.median = quantile(0.5);
  s.p25 = quantile(0.25);
  s.p75 = quantile(0.75);
  s.min = v.front();
  s.max = v.back();
  return s;
}

BenchReport run_bench(const ExperimentConfig& config, const BenchOptions& options, bool progress) {
  if (options.frames < 1 || options.clip_repetitions < 1 || options.warmup < 0)
    throw Error("bench: expected frames >= 1, clip repetitions >= 1, warm-up >= 0");
  at::set_num_threads(std::max(1, config.train.threads));
  BenchReport report;
  report.input_size = config.model.input_size;
  report.clip_length = config.data.clip_length;
  report.backbone_width = config.model.backbone_width;
  report.threads = at::get_num_threads();
  report.precision = config.model.precision;
  report.heads_precision = config.infer.heads_precision;
  report.flow_method = config.prep.flow.method;
  report.lanes_source = "detect";

  torch::manual_seed(config.train.seed);
  model::ImportanceNet net(config.model);
  net->eval();
  for (const auto& p : net->parameters()) report.parameters += p.numel();
  const int T = config.data.clip_length, S = config.model.input_size;
  prep::PrepConfig prep = config.prep;
  prep.lanes = "detect";

  for (int n : options.objects) {
    if (n < 1) throw Error("bench: expected at least one object, got " + std::to_string(n));
    SyntheticStream stream(options.width, options.height, n, S);
    StreamingEstimator estimator(net, config.data, prep, config.infer);
    const int total = T + options.warmup + options.frames;
    ProgressBar bar("bench N=" + std::to_string(n), total + options.warmup + options.clip_repetitions, "steps",
                    progress);

    data::Drive drive;
    drive.id = "bench";
    drive.annotation_file = "bench";
    drive.image_width = options.width;
    drive.image_height = options.height;
    std::deque<torch::Tensor> v_images, m_images;  // the last T frames' V and M, [3, S, S]
    std::vector<std::vector<double>> stage(13);
    std::vector<double> stream_ms;
    FrameResult last;
    cv::Mat semantic;
    for (int f = 0; f < total; ++f) {
      StreamFrame in;
      in.rgb = stream.rgb(f);
      in.objects = stream.boxes(f);
      semantic = in.semantic = stream.semantic(f);
      last = estimator.push(in);
      for (const auto& b : in.objects) drive.rows.push_back({f, b.track_id, b.box, 0});
      drive.yaw_rate_deg_s.push_back(0.0);
      drive.num_frames = f + 1;
      v_images.push_back(image_tensor(estimator.last_frame_image()));
      m_images.push_back(image_tensor(estimator.last_flow_image()));
      while (static_cast<int>(v_images.size()) > T) v_images.pop_front(), m_images.pop_front();
      if (f >= T + options.warmup) {
        const StageTimes& t = estimator.last_times();
        stream_ms.push_back(t.total_ms);
        const double values[13] = {t.resize_ms, t.flow_ms, t.lanes_ms, t.frame_backbone_ms, t.flow_backbone_ms,
                                   t.semantic_backbone_ms, t.clip_ms, t.roi_ms, t.lstm_ms, t.heads_ms,
                                   t.total_ms, static_cast<double>(t.roi_computed), t.gather_ms};
        for (int k = 0; k < 13; ++k) stage[k].push_back(values[k]);
      }
      bar.advance();
    }

    BenchResult r;
    r.objects = n;
    r.stream_ms = spread_of(stream_ms);
    auto med = [&](int k) { return spread_of(stage[k]).median; };
    r.stages.resize_ms = med(0);
    r.stages.flow_ms = med(1);
    r.stages.lanes_ms = med(2);
    r.stages.frame_backbone_ms = med(3);
    r.stages.flow_backbone_ms = med(4);
    r.stages.semantic_backbone_ms = med(5);
    r.stages.clip_ms = med(6);
    r.stages.roi_ms = med(7);
    r.stages.lstm_ms = med(8);
    r.stages.heads_ms = med(9);
    r.stages.total_ms = med(10);
    r.stages.roi_computed = static_cast<int>(med(11));
    r.stages.gather_ms = med(12);
    r.stages.objects = n;

    // ---- from scratch: the clip of the last frame through ImportanceNet::forward ----
    const int end = total - 1;
    const data::Clip clip = data::build_clip(drive, end, config.data);
    const train::BatchBuilder builder(config.model, {drive}, nullptr);
    model::ClipBatch batch = builder.build({&clip}, train::InputNeeds{}).inputs;
    set_batch_lanes(batch, estimator.last_lanes());
    batch.frames = torch::stack(std::vector<torch::Tensor>(v_images.begin(), v_images.end())).unsqueeze(0);
    batch.flows = torch::stack(std::vector<torch::Tensor>(m_images.begin(), m_images.end())).unsqueeze(0);
    if (estimator.needs_semantic()) batch.semantic = image_tensor(semantic).unsqueeze(0);
    std::vector<double> clip_ms;
    model::ModelOutput out;
    {
      torch::NoGradGuard no_grad;
      for (int i = 0; i < options.warmup + options.clip_repetitions; ++i) {
        const auto start = Clock::now();
        out = net->forward(batch);
        if (i >= options.warmup) clip_ms.push_back(elapsed_ms(start));
        bar.advance();
      }
    }
    bar.finish();
    r.clip_ms = spread_of(clip_ms);
    r.clip_e2e_ms = r.clip_ms.median + r.stages.flow_ms + r.stages.lanes_ms + r.stages.resize_ms;
    r.speedup = r.stream_ms.median > 0 ? r.clip_e2e_ms / r.stream_ms.median : 0;
    const auto scores = out.scores[0];
    for (size_t o = 0; o < last.objects.size(); ++o)
      r.max_abs_diff = std::max(r.max_abs_diff,
                                std::abs(static_cast<double>(last.objects[o].score) - scores[o].item<double>()));
    report.results.push_back(r);
  }
  return report;
}

std::string bench_table(const BenchReport& rep) {
  std::string out;
  char line[512];
  std::snprintf(line, sizeof line,
                "toi bench: S=%d, T=%d, backbone width %d, %.1f M parameters, %d threads, backbones %s, heads %s, "
                "flow %s, lanes %s\n\n",
                rep.input_size, rep.clip_length, rep.backbone_width, rep.parameters / 1e6, rep.threads,
                rep.precision.c_str(), rep.heads_precision.c_str(), rep.flow_method.c_str(), rep.lanes_source.c_str());
  out += line;
  out += "   N | clip ms (median [min, max]) | clip+new inputs ms | stream ms/frame (median [p25, p75]) |   FPS | speed-up | max |diff|\n";
  out += "-----|-----------------------------|--------------------|-------------------------------------|-------|----------|----------\n";
  for (const auto& r : rep.results) {
    std::snprintf(line, sizeof line, "%4d | %8.1f [%7.1f, %7.1f]    | %18.1f | %8.1f [%7.1f, %7.1f]            | %5.1f | %7.1fx | %.2e\n",
                  r.objects, r.clip_ms.median, r.clip_ms.min, r.clip_ms.max, r.clip_e2e_ms, r.stream_ms.median,
                  r.stream_ms.p25, r.stream_ms.p75, 1000.0 / r.stream_ms.median, r.speedup, r.max_abs_diff);
    out += line;
  }
  out += "\nstreaming, per stage (median ms per new frame):\n";
  out += "   N |  resize |   flow |  lanes | V backbone | M backbone | G backbone |   clip |   ROI |  LSTM proj | gather |  heads | ROI computed\n";
  for (const auto& r : rep.results) {
    const auto& s = r.stages;
    std::snprintf(line, sizeof line, "%4d | %7.1f | %6.1f | %6.1f | %10.1f | %10.1f | %10.1f | %6.1f | %5.1f | %10.1f | %6.1f | %6.1f | %d\n",
                  r.objects, s.resize_ms, s.flow_ms, s.lanes_ms, s.frame_backbone_ms, s.flow_backbone_ms,
                  s.semantic_backbone_ms, s.clip_ms, s.roi_ms, s.lstm_ms, s.gather_ms, s.heads_ms, s.roi_computed);
    out += line;
  }
  return out;
}

std::string bench_json(const BenchReport& rep) {
  using nlohmann::json;
  auto spread = [](const Spread& s) {
    return json{{"median", s.median}, {"min", s.min}, {"max", s.max}, {"p25", s.p25}, {"p75", s.p75}, {"count", s.count}};
  };
  json results = json::array();
  for (const auto& r : rep.results) {
    const auto& s = r.stages;
    results.push_back({{"objects", r.objects},
                       {"clip_ms", r.clip_ms.median},
                       {"clip_ms_spread", spread(r.clip_ms)},
                       {"clip_e2e_ms", r.clip_e2e_ms},
                       {"stream_ms_per_frame", r.stream_ms.median},
                       {"stream_ms_spread", spread(r.stream_ms)},
                       {"fps", r.stream_ms.median > 0 ? 1000.0 / r.stream_ms.median : 0.0},
                       {"speedup", r.speedup},
                       {"max_abs_diff", r.max_abs_diff},
                       {"stages_ms",
                        {{"resize", s.resize_ms},
                         {"flow", s.flow_ms},
                         {"lanes", s.lanes_ms},
                         {"backbones", s.backbones_ms()},
                         {"frame_backbone", s.frame_backbone_ms},
                         {"flow_backbone", s.flow_backbone_ms},
                         {"semantic_backbone", s.semantic_backbone_ms},
                         {"clip_inputs", s.clip_ms},
                         {"roi", s.roi_ms},
                         {"lstm", s.lstm_ms},
                         {"gather", s.gather_ms},
                         {"heads", s.heads_ms}}},
                       {"roi_computed_per_frame", s.roi_computed}});
  }
  json doc{{"results", results},
           {"config",
            {{"input_size", rep.input_size},
             {"clip_length", rep.clip_length},
             {"backbone_width", rep.backbone_width},
             {"parameters", rep.parameters},
             {"threads", rep.threads},
             {"precision", rep.precision},
             {"heads_precision", rep.heads_precision},
             {"flow_method", rep.flow_method},
             {"lanes", rep.lanes_source}}}};
  return doc.dump(2) + "\n";
}

}  // namespace toi::infer
