#include "infer/bench.h"

#include "infer/streaming_estimator.h"

#include "infer/precision.h"
#include "model/int8_backbone.h"

#include <nlohmann/json.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <deque>
#include <map>

#include "core/error.h"
#include "core/process.h"
#include "core/progress.h"
#include "data/dataset.h"
#include "model/machine.h"
#include "model/model_info.h"
#include "prep/semantic.h"
#include "run/batch_builder.h"
#include "toi_build_commit.h"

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

namespace {

// The last T frames' inputs of a streamed drive, kept to rebuild its last clip from scratch.
struct StreamedDrive {
  data::Drive drive;
  std::deque<torch::Tensor> v_images, m_images;  // [3, S, S] each
  cv::Mat semantic;
  FrameResult last;
  std::vector<double> total_ms;
  std::vector<StageTimes> stages;  // of the measured pushes
};

// Pushes T + warm-up + measured frames of N objects; times the measured ones.
StreamedDrive stream_frames(StreamingEstimator& estimator, const SyntheticStream& stream, const BenchOptions& options,
                            int clip_length, ProgressBar& bar) {
  StreamedDrive d;
  d.drive.id = d.drive.annotation_file = "bench";
  d.drive.image_width = options.width;
  d.drive.image_height = options.height;
  const int total = clip_length + options.warmup + options.frames;
  for (int f = 0; f < total; ++f) {
    StreamFrame in;
    in.rgb = stream.rgb(f);
    in.objects = stream.boxes(f);
    d.semantic = in.semantic = stream.semantic(f);
    d.last = estimator.push(in);
    for (const auto& b : in.objects) d.drive.rows.push_back({f, b.track_id, b.box, 0});
    d.drive.yaw_rate_deg_s.push_back(0.0);
    d.drive.num_frames = f + 1;
    d.v_images.push_back(run::rgb_to_chw_float(estimator.last_frame_image()));
    d.m_images.push_back(run::rgb_to_chw_float(estimator.last_flow_image()));
    while (static_cast<int>(d.v_images.size()) > clip_length) d.v_images.pop_front(), d.m_images.pop_front();
    if (f >= clip_length + options.warmup) {
      d.total_ms.push_back(estimator.last_times().total_ms);
      d.stages.push_back(estimator.last_times());
    }
    bar.advance();
  }
  return d;
}

// Per-stage medians of the measured pushes.
StageTimes median_stages(const std::vector<StageTimes>& all, int objects) {
  auto med = [&](double StageTimes::*field) {
    std::vector<double> v;
    for (const auto& t : all) v.push_back(t.*field);
    return spread_of(v).median;
  };
  StageTimes s;
  for (const auto& [name, field] : stage_ms_fields()) s.*field = med(field);
  std::vector<double> computed;
  for (const auto& t : all) computed.push_back(t.roi_computed);
  s.roi_computed = static_cast<int>(spread_of(computed).median);
  s.objects = objects;
  return s;
}

// The streamed drive's last clip through ImportanceNet::forward: warm-up, then timed repetitions.
model::ModelOutput clip_from_scratch(model::ImportanceNet& net, const StreamedDrive& d, const StreamingEstimator& estimator,
                                     const ExperimentConfig& config, const BenchOptions& options,
                                     std::vector<double>& clip_ms, ProgressBar& bar) {
  const data::Clip clip = data::build_clip(d.drive, d.drive.num_frames - 1, config.data);
  const run::BatchBuilder builder(config.model, {d.drive}, nullptr);
  model::ClipBatch batch = builder.build({&clip}, run::InputNeeds{}).inputs;
  set_batch_lanes(batch, estimator.last_lanes());
  batch.frames = torch::stack(std::vector<torch::Tensor>(d.v_images.begin(), d.v_images.end())).unsqueeze(0);
  batch.flows = torch::stack(std::vector<torch::Tensor>(d.m_images.begin(), d.m_images.end())).unsqueeze(0);
  if (estimator.needs_semantic()) batch.semantic = run::rgb_to_chw_float(d.semantic).unsqueeze(0);
  torch::NoGradGuard no_grad;
  model::ModelOutput out;
  for (int i = 0; i < options.warmup + options.clip_repetitions; ++i) {
    const auto start = Clock::now();
    out = net->forward(batch);
    if (i >= options.warmup) clip_ms.push_back(elapsed_ms(start));
    bar.advance();
  }
  return out;
}

// FLOPs of each streaming stage for one new frame with N new boxes, and of the whole clip.
StageFlops stage_flops(const model::ModelConfig& c, int clip_length, int objects) {
  StageFlops f;
  for (const auto& [part, flops] : model::flops_per_clip(c, clip_length, objects, /*inference=*/true)) {
    f.clip += flops;
    if (part == "lstm_projection") f.lstm = flops / clip_length;  // the new frame's N boxes
    else if (part != "backbones") f.heads += flops;
  }
  f.lstm_weights = f.lstm / (2.0 * objects);  // a linear map: 2 FLOPs per weight and row
  f.heads_parts = model::heads_parts(c, clip_length, objects);
  if (!c.image_free) {
    f.frame_backbone = f.flow_backbone = 2.0 * model::resnet18_macs(c.backbone_width, c.input_size);
    if (c.use_spatial && c.use_disg && c.use_semantics) f.semantic_backbone = f.frame_backbone;
  }
  return f;
}


}  // namespace

namespace {

// One precision of the benchmark: the config it runs (model.precision, infer.heads_precision)
// and whether the backbones run in int8.
struct PrecisionRun {
  std::string label;
  ExperimentConfig config;
  bool int8 = false;
};

std::vector<PrecisionRun> precision_runs(const ExperimentConfig& config, const std::vector<std::string>& asked,
                                         std::vector<std::string>& skipped) {
  if (asked.empty()) {
    return {PrecisionRun{"config", config, config.model.precision == "int8"}};
  }
  std::vector<std::string> labels;
  for (const auto& a : asked) {
    if (a == "all") labels.insert(labels.end(), {"fp32", "bf16", "int8"});
    else if (a == "fp32" || a == "bf16" || a == "int8") labels.push_back(a);
    else throw Error("bench: precision '" + a + "' (expected fp32 | bf16 | int8 | all)");
  }
  std::vector<PrecisionRun> runs;
  for (const auto& label : labels) {
    if (std::any_of(runs.begin(), runs.end(), [&](const PrecisionRun& r) { return r.label == label; })) continue;
    PrecisionRun run{label, config, label == "int8"};
    run.config.model.precision = label;  // int8: the LSTM projection's precision follows it
    run.config.infer.heads_precision = label == "bf16"   ? "bf16"
                                       : label == "int8" ? choose_precision("auto", config, "").heads
                                                         : "fp32";
    if (label == "bf16" && !model::cpu_has_bf16_kernels()) {
      skipped.push_back(model::onednn_isa_cap().empty()
                            ? "bf16: no AVX-512 here, LibTorch's bf16 falls back to reference kernels (minutes a frame)"
                            : "bf16: oneDNN is capped at ONEDNN_MAX_CPU_ISA=" + model::onednn_isa_cap() +
                                  ", below AVX-512, where it has no bf16 kernels");
      continue;
    }
    if (label == "int8" && (config.model.image_free || !model::onednn_qengine_available())) {
      skipped.push_back(config.model.image_free ? "int8: an image-free model has no backbones"
                                                : "int8: this LibTorch has no ONEDNN quantized engine");
      continue;
    }
    runs.push_back(run);
  }
  return runs;
}

// int8 backbones for `net`, calibrated on the first T frames of `stream` (V, M, G as the
// streaming estimator makes them) through the fp32 graph.
void install_int8_from_stream(model::ImportanceNet& net, const PrecisionRun& run, const prep::PrepConfig& prep,
                              const SyntheticStream& stream) {
  InferConfig fp32 = run.config.infer;
  fp32.heads_precision = "fp32";
  StreamingEstimator estimator(net, run.config.data, prep, fp32);
  std::map<model::BackboneKind, std::vector<torch::Tensor>> images;
  for (int f = 0; f < run.config.data.clip_length; ++f) {
    StreamFrame in;
    in.rgb = stream.rgb(f);
    in.objects = stream.boxes(f);
    in.semantic = stream.semantic(f);
    estimator.push(in);
    images[model::BackboneKind::kFrame].push_back(run::rgb_to_chw_float(estimator.last_frame_image()));
    images[model::BackboneKind::kFlow].push_back(run::rgb_to_chw_float(estimator.last_flow_image()));
    images[model::BackboneKind::kSemantic].push_back(run::rgb_to_chw_float(in.semantic));
  }
  std::map<model::BackboneKind, model::BackboneRanges> ranges;
  for (auto& [kind, list] : images)
    if (!net->backbone(kind).is_empty()) net->record_backbone_ranges(kind, torch::stack(list), ranges[kind]);
  net->set_int8_backbones(ranges, model::int8_full_range());
}

// One precision, every N.
void bench_precision(const PrecisionRun& run, const BenchOptions& options, bool progress, BenchReport& report) {
  const ExperimentConfig& config = run.config;
  torch::manual_seed(config.train.seed);
  model::ImportanceNet net(config.model);
  net->eval();
  if (report.parameters == 0)
    for (const auto& p : net->parameters()) report.parameters += p.numel();
  const int T = config.data.clip_length, S = config.model.input_size;
  prep::PrepConfig prep = config.prep;
  prep.lanes = "detect";
  for (int n : options.objects) {
    if (n < 1) throw Error("bench: expected at least one object, got " + std::to_string(n));
    const SyntheticStream stream(options.width, options.height, n, S);
    if (run.int8 && !net->has_int8_backbones()) install_int8_from_stream(net, run, prep, stream);
    StreamingEstimator estimator(net, config.data, prep, config.infer);
    ProgressBar bar("bench " + run.label + " N=" + std::to_string(n),
                    T + 2 * options.warmup + options.frames + options.clip_repetitions, "steps", progress);
    const StreamedDrive d = stream_frames(estimator, stream, options, T, bar);
    BenchResult r;
    r.precision = run.label;
    r.backbone_precision = run.int8 ? "int8" : config.model.precision;
    r.heads_precision = config.infer.heads_precision;
    r.lstm_precision = model::linear_precision_name(net->lstm_projection_precision());
    r.int8_full_range = model::int8_full_range();
    r.objects = n;
    r.stream_ms = spread_of(d.total_ms);
    r.stages = median_stages(d.stages, n);
    r.flops = stage_flops(config.model, T, n);
    std::vector<double> clip_ms;
    const model::ModelOutput out = clip_from_scratch(net, d, estimator, config, options, clip_ms, bar);
    bar.finish();
    r.clip_ms = spread_of(clip_ms);
    r.clip_e2e_ms = r.clip_ms.median + r.stages.flow_ms + r.stages.lanes_ms + r.stages.resize_ms;
    r.speedup = r.stream_ms.median > 0 ? r.clip_e2e_ms / r.stream_ms.median : 0;
    const auto scores = out.scores[0];
    for (size_t o = 0; o < d.last.objects.size(); ++o)
      r.max_abs_diff = std::max(r.max_abs_diff,
                                std::abs(static_cast<double>(d.last.objects[o].score) - scores[o].item<double>()));
    report.results.push_back(r);
  }
}

}  // namespace

double stage_share(const model::MachineRate& machine, const std::string& precision, bool convolution, double flops,
                   double ms) {
  const double rate = precision == "int8"   ? machine.int8_conv3x3_gops
                      : precision == "bf16" ? machine.bf16_gemm_gflops
                      : convolution         ? machine.conv3x3_gflops
                                            : machine.sgemm_gflops;
  return rate > 0 && ms > 0 ? flops / 1e6 / ms / rate : 0.0;
}

namespace {
double weight_megabytes(const std::string& precision, double weights) {
  return weights * (precision == "int8" ? 1 : precision == "bf16" ? 2 : 4) / 1e6;
}
// The time reading `weights` once takes at the in-process read rate (0 when not measured).
double read_floor_ms(const model::MachineRate& machine, const std::string& precision, double weights) {
  return machine.read_gbps > 0 ? weight_megabytes(precision, weights) / machine.read_gbps : 0.0;
}
}  // namespace

double stage_roofline_share(const model::MachineRate& machine, const std::string& precision, bool convolution,
                            double flops, double weights, double ms) {
  const double share = stage_share(machine, precision, convolution, flops, ms);  // compute floor / ms
  return std::max(share, ms > 0 ? read_floor_ms(machine, precision, weights) / ms : 0.0);
}

namespace {
// The precision each kind of heads part runs in (HeadsFloor).
std::string part_precision(const std::string& kind, const std::string& heads) {
  if (heads != "int8") return heads == "bf16" ? "bf16" : "fp32";
  const std::string small_products = model::cpu_has_native_bf16() ? "bf16" : "fp32";
  if (kind == "products") return "int8";
  if (kind == "attention" || kind == "recurrence") return small_products;
  if (kind == "read") return model::linear_precision_name(model::memory_bound_precision(model::LinearPrecision::kInt8));
  return "fp32";
}
}  // namespace

HeadsFloor heads_floor(const model::MachineRate& machine, const std::vector<model::HeadsPart>& parts,
                       const std::string& heads_precision) {
  HeadsFloor floor;
  for (const model::HeadsPart& p : parts) {
    const std::string precision = part_precision(p.kind, heads_precision);
    const double share_per_ms = stage_share(machine, precision, false, p.flops, 1.0);  // compute floor, ms
    const double ms = std::max(share_per_ms, read_floor_ms(machine, precision, p.weights));
    floor.parts_ms.emplace_back(p.kind, ms);
    floor.precisions.emplace_back(p.kind, precision);
    floor.ms += ms;
  }
  return floor;
}

std::string cpu_class() {
  // Under ONEDNN_MAX_CPU_ISA the class says what oneDNN was allowed, beside what the CPU has.
  const std::string cap = model::onednn_isa_cap(), capped = cap.empty() ? "" : " (oneDNN capped at " + cap + ")";
  if (model::cpu_has_flag("avx512f")) {
    const bool vnni = model::cpu_has_flag("avx512_vnni"), bf16 = model::cpu_has_flag("avx512_bf16");
    return std::string("avx512") + (vnni ? "-vnni" : "") + (bf16 ? "-bf16" : "") + capped;
  }
  return (model::cpu_has_flag("avx2") ? "avx2" : "other") + capped;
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
  report.cpu = model::cpu_description();
  report.cpu_class = cpu_class();
  report.commit = TOI_BUILD_COMMIT;
  const std::vector<PrecisionRun> runs = precision_runs(config, options.precisions, report.skipped);
  const bool bf16 = model::cpu_has_bf16_kernels() && std::any_of(runs.begin(), runs.end(), [](const PrecisionRun& r) {
    return r.config.model.precision != "fp32" || r.config.infer.heads_precision != "fp32";  // int8 too: bf16 LSTM projection
  });
  report.machine = model::measure_machine_rate(bf16);
  if (std::any_of(runs.begin(), runs.end(), [](const PrecisionRun& r) { return r.int8; }))
    report.machine.int8_conv3x3_gops = model::measure_int8_conv_gops(model::int8_full_range());
  report.machine.read_gbps = model::measure_read_gbps();  // the LSTM projection's roofline
  for (const PrecisionRun& run : runs) bench_precision(run, options, progress, report);
  return report;
}

namespace {

// GFLOP and GFLOP/s of the stages that do arithmetic, one row per N.
// The arithmetic stages of a result: name, precision, convolution or matrix product, GFLOP, ms.
struct RatedStage {
  const char* name;
  std::string precision;
  bool convolution;
  double flops, ms;
  double weights = 0;  // read once per new frame, for the roofline (0: not counted, compute-bound)
  const std::vector<model::HeadsPart>* parts = nullptr;  // the heads: their floor part by part
  double share(const model::MachineRate& m) const { return stage_share(m, precision, convolution, flops, ms); }
  double roofline(const model::MachineRate& m) const {
    if (parts) return ms > 0 ? heads_floor(m, *parts, precision).ms / ms : 0.0;
    return stage_roofline_share(m, precision, convolution, flops, weights, ms);
  }
};
std::vector<RatedStage> rated_stages(const BenchResult& r) {
  const auto& s = r.stages;
  const auto& f = r.flops;
  return {{"frame_backbone", r.backbone_precision, true, f.frame_backbone, s.frame_backbone_ms},
          {"flow_backbone", r.backbone_precision, true, f.flow_backbone, s.flow_backbone_ms},
          {"semantic_backbone", r.backbone_precision, true, f.semantic_backbone, s.semantic_backbone_ms},
          {"lstm", r.lstm_precision, false, f.lstm, s.lstm_ms, f.lstm_weights},
          {"heads", r.heads_precision, false, f.heads, s.heads_ms, 0, &f.heads_parts}};
}

std::string roofline_table(const BenchReport& rep);

std::string stage_rate_table(const BenchReport& rep) {
  std::string out =
      "\nstreaming, per arithmetic stage: GFLOP per new frame @ GFLOP/s reached (share of the in-process rate of its "
      "precision)\n";
  out += "prec    N | V backbone            | M backbone            | G backbone            | LSTM proj             | heads                 | per new frame\n";
  char line[768];
  auto cell = [&](const RatedStage& st) {
    char c[96];
    std::snprintf(c, sizeof c, "%5.2f @ %6.1f %-4s %3.0f%%", st.flops / 1e9, st.ms > 0 ? st.flops / 1e6 / st.ms : 0.0,
                  st.precision.c_str(), 100.0 * st.share(rep.machine));
    return std::string(c);
  };
  for (const auto& r : rep.results) {
    const auto st = rated_stages(r);
    std::snprintf(line, sizeof line, "%-6s %2d | %s | %s | %s | %s | %s | %5.2f @ %6.1f\n", r.precision.c_str(), r.objects,
                  cell(st[0]).c_str(), cell(st[1]).c_str(), cell(st[2]).c_str(), cell(st[3]).c_str(), cell(st[4]).c_str(),
                  r.flops.per_frame() / 1e9, r.stream_ms.median > 0 ? r.flops.per_frame() / 1e6 / r.stream_ms.median : 0.0);
    out += line;
  }
  out += roofline_table(rep);
  return out;
}

// One row's heads against their floor: each kind of part at its precision's rate (HeadsFloor).
std::string heads_floor_line(const model::MachineRate& machine, const BenchResult& r, const RatedStage& st) {
  const HeadsFloor floor = heads_floor(machine, *st.parts, st.precision);
  std::string parts;
  char c[96];
  for (size_t i = 0; i < floor.parts_ms.size(); ++i) {
    if (floor.parts_ms[i].second <= 0) continue;
    std::snprintf(c, sizeof c, "%s%s %s %.2f", parts.empty() ? "" : ", ", floor.parts_ms[i].first.c_str(),
                  floor.precisions[i].second.c_str(), floor.parts_ms[i].second);
    parts += c;
  }
  char line[512];
  std::snprintf(line, sizeof line, "%-6s %2d | heads floor %5.2f ms (%s) | %5.2f ms taken | %3.0f%%\n", r.precision.c_str(),
                r.objects, floor.ms, parts.c_str(), st.ms, st.ms > 0 ? 100.0 * floor.ms / st.ms : 0.0);
  return line;
}

// The LSTM projection against its roofline: its weights read once per frame at the read rate; the
// heads against their floor part by part.
std::string roofline_table(const BenchReport& rep) {
  if (rep.machine.read_gbps <= 0) return "";
  char line[256];
  std::snprintf(line, sizeof line,
                "\nLSTM projection against the roofline (in-process read rate %.1f GB/s): its weights, MB, read once a "
                "new frame -> the floor they set, ms; share of the roofline (the larger floor over the time taken)\n",
                rep.machine.read_gbps);
  std::string out = line;
  for (const auto& r : rep.results)
    for (const RatedStage& st : rated_stages(r)) {
      if (std::string(st.name) == "heads") {
        out += heads_floor_line(rep.machine, r, st);
        continue;
      }
      if (std::string(st.name) != "lstm") continue;
      std::snprintf(line, sizeof line, "%-6s %2d | %6.1f MB %-4s -> %5.2f ms | %5.2f ms taken | %3.0f%%\n",
                    r.precision.c_str(), r.objects, weight_megabytes(st.precision, st.weights), st.precision.c_str(),
                    read_floor_ms(rep.machine, st.precision, st.weights), st.ms, 100.0 * st.roofline(rep.machine));
      out += line;
    }
  return out;
}

}  // namespace

std::string bench_table(const BenchReport& rep) {
  std::string out;
  char line[512];
  std::snprintf(line, sizeof line,
                "toi bench: S=%d, T=%d, backbone width %d, %.1f M parameters, %d threads, backbones %s, heads %s, "
                "flow %s, lanes %s\n\n",
                rep.input_size, rep.clip_length, rep.backbone_width, rep.parameters / 1e6, rep.threads,
                rep.precision.c_str(), rep.heads_precision.c_str(), rep.flow_method.c_str(), rep.lanes_source.c_str());
  out += line;
  std::snprintf(line, sizeof line, "CPU %s [class %s], commit %s; measured here: SGEMM %.0f GFLOP/s, 3x3 convolution %.0f GFLOP/s, bf16 GEMM %s, int8 3x3 convolution %s, read %.1f GB/s\n",
                rep.cpu.c_str(), rep.cpu_class.c_str(), rep.commit.c_str(), rep.machine.sgemm_gflops, rep.machine.conv3x3_gflops,
                rep.machine.bf16_gemm_gflops > 0 ? (std::to_string(static_cast<int>(rep.machine.bf16_gemm_gflops)) + " GFLOP/s").c_str()
                                                 : "not measured (fp32 run, or no bf16 kernels on this CPU)",
                rep.machine.int8_conv3x3_gops > 0 ? (std::to_string(static_cast<int>(rep.machine.int8_conv3x3_gops)) + " GOP/s").c_str()
                                                  : "not measured",
                rep.machine.read_gbps);
  out += line;
  for (const auto& s : rep.skipped) out += "skipped " + s + "\n";
  out += "\n";
  out += "prec    N | backbones heads | clip ms (median [min, max]) | clip+new inputs ms | stream ms/frame (median [p25, p75]) |   FPS | speed-up | max |diff|\n";
  out += "----------|-----------------|-----------------------------|--------------------|-------------------------------------|-------|----------|----------\n";
  for (const auto& r : rep.results) {
    std::snprintf(line, sizeof line, "%-6s %2d | %-9s %-5s | %8.1f [%7.1f, %7.1f]    | %18.1f | %8.1f [%7.1f, %7.1f]            | %5.1f | %7.1fx | %.2e\n",
                  r.precision.c_str(), r.objects,
                  (r.backbone_precision == "int8" && !r.int8_full_range ? std::string("int8(7b)") : r.backbone_precision).c_str(),
                  r.heads_precision.c_str(), r.clip_ms.median, r.clip_ms.min, r.clip_ms.max, r.clip_e2e_ms, r.stream_ms.median,
                  r.stream_ms.p25, r.stream_ms.p75, 1000.0 / r.stream_ms.median, r.speedup, r.max_abs_diff);
    out += line;
  }
  out += "\nstreaming, per stage (median ms per new frame):\n";
  out += "prec    N |  resize |   flow |  lanes | V backbone | M backbone | G backbone |   clip |   ROI |  LSTM proj | gather |  heads | reasons | other | ROI computed\n";
  for (const auto& r : rep.results) {
    const auto& s = r.stages;
    std::snprintf(line, sizeof line, "%-6s %2d | %7.1f | %6.1f | %6.1f | %10.1f | %10.1f | %10.1f | %6.1f | %5.1f | %10.1f | %6.1f | %6.1f | %7.1f | %5.1f | %d\n",
                  r.precision.c_str(), r.objects, s.resize_ms, s.flow_ms, s.lanes_ms, s.frame_backbone_ms, s.flow_backbone_ms,
                  s.semantic_backbone_ms, s.clip_ms, s.roi_ms, s.lstm_ms, s.gather_ms, s.heads_ms, s.reasons_ms, s.other_ms,
                  s.roi_computed);
    out += line;
  }
  out += stage_rate_table(rep);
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
    results.push_back({{"precision", r.precision},
                       {"backbone_precision", r.backbone_precision},
                       {"heads_precision", r.heads_precision},
                       {"int8_activations", r.backbone_precision == "int8" ? (r.int8_full_range ? "8-bit" : "7-bit") : ""},
                       {"objects", r.objects},
                       {"gflop_per_frame", r.flops.per_frame() / 1e9},
                       {"clip_ms", r.clip_ms.median},
                       {"clip_ms_spread", spread(r.clip_ms)},
                       {"clip_e2e_ms", r.clip_e2e_ms},
                       {"stream_ms_per_frame", r.stream_ms.median},
                       {"stream_ms_spread", spread(r.stream_ms)},
                       {"fps", r.stream_ms.median > 0 ? 1000.0 / r.stream_ms.median : 0.0},
                       {"speedup", r.speedup},
                       {"max_abs_diff", r.max_abs_diff},
                       {"lstm_precision", r.lstm_precision},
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
                         {"heads", s.heads_ms},
                         {"reasons", s.reasons_ms},
                         {"other", s.other_ms}}},
                       {"roi_computed_per_frame", s.roi_computed},
                       {"stages_gflop",
                        {{"frame_backbone", r.flops.frame_backbone / 1e9},
                         {"flow_backbone", r.flops.flow_backbone / 1e9},
                         {"semantic_backbone", r.flops.semantic_backbone / 1e9},
                         {"lstm", r.flops.lstm / 1e9},
                         {"heads", r.flops.heads / 1e9},
                         {"clip", r.flops.clip / 1e9}}}});
    json share, roofline, precision;  // per arithmetic stage: share of the in-process rate of its precision
    for (const auto& st : rated_stages(r)) {
      share[st.name] = st.share(rep.machine);
      roofline[st.name] = st.roofline(rep.machine);
      precision[st.name] = st.precision;
    }
    results.back()["stages_share"] = share;
    results.back()["stages_roofline_share"] = roofline;
    results.back()["lstm_weights_m"] = r.flops.lstm_weights / 1e6;
    results.back()["stages_precision"] = precision;
    const HeadsFloor floor = heads_floor(rep.machine, r.flops.heads_parts, r.heads_precision);
    json parts_ms, parts_precision;
    for (size_t i = 0; i < floor.parts_ms.size(); ++i) {
      parts_ms[floor.parts_ms[i].first] = floor.parts_ms[i].second;
      parts_precision[floor.precisions[i].first] = floor.precisions[i].second;
    }
    results.back()["heads_floor"] = {{"ms", floor.ms}, {"parts_ms", parts_ms}, {"parts_precision", parts_precision}};
  }
  const auto& m = rep.machine;
  json doc{{"commit", rep.commit},
           {"cpu", rep.cpu},
           {"cpu_class", rep.cpu_class},
           {"skipped", rep.skipped},
           {"machine_gflops",
            {{"sgemm", m.sgemm_gflops}, {"conv3x3", m.conv3x3_gflops}, {"bf16_gemm", m.bf16_gemm_gflops},
             {"int8_conv3x3", m.int8_conv3x3_gops}}},
           {"machine_read_gbps", m.read_gbps},
           {"results", results},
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
