#include "infer/predict.h"

#include "infer/run.h"
#include "infer/streaming_estimator.h"

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <memory>

#include "core/error.h"
#include "core/fs.h"
#include "core/progress.h"
#include "core/text.h"
#include "data/parsers.h"
#include "infer/box_baseline_frames.h"
#include "infer/boxes_file.h"
#include "infer/draw.h"
#include "infer/drive_folder.h"
#include "infer/writers.h"
#include "model/weights.h"
#include "prep/flow.h"
#include "prep/lanes.h"
#include "prep/semantic.h"
#include "prep/torchscript_segmenter.h"
#include "train/baseline_run.h"
#include "train/trainer.h"

namespace toi::infer {
namespace fs = std::filesystem;

namespace {

std::string frame_name(int frame) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%010d", frame);
  return buf;
}

// "kind:ARG" -> ARG (or "" when the spec is of another kind).
std::string spec_arg(const std::string& spec, const std::string& kind) {
  const std::string prefix = kind + ":";
  return spec.rfind(prefix, 0) == 0 ? spec.substr(prefix.size()) : "";
}

// G per frame from prep.semantic: png:DIR (DIR/XXXX/%010d.png train ids) or torchscript:FILE.
class SemanticSource {
 public:
  SemanticSource(const prep::PrepConfig& prep, const data::Drive& drive) : prep_(prep), drive_(drive) {
    if (!(dir_ = spec_arg(prep.semantic, "png")).empty()) {
      if (!fs::is_directory(dir_)) throw Error(dir_, 0, "prep.semantic png:DIR: folder not found");
    } else if (const std::string file = spec_arg(prep.semantic, "torchscript"); !file.empty()) {
      segmenter_ = prep::make_torchscript_segmenter(file, prep.threads, prep.segmenter_size);
    } else {
      throw Error("the model uses semantics (model.use_semantics) but prep.semantic is '" + prep.semantic +
                  "': set prep.semantic=png:DIR or torchscript:FILE, or model.use_semantics=false");
    }
  }
  // -> [S, S] CV_8UC3 RGB palette image.
  cv::Mat image(int frame, const cv::Mat& rgb) {
    cv::Mat labels;
    std::string origin;
    if (!dir_.empty()) {
      origin = dir_ + "/" + drive_.id + "/" + frame_name(frame) + ".png";
      labels = prep::read_label_png(origin, drive_.image_width, drive_.image_height, prep_);
    } else {
      origin = segmenter_->describe();
      labels = segmenter_->segment(rgb);
    }
    cv::Mat coloured = prep::colour_labels(labels, origin), out;
    cv::resize(coloured, out, cv::Size(prep_.input_size, prep_.input_size), 0, 0, cv::INTER_NEAREST);
    return out;
  }

 private:
  prep::PrepConfig prep_;
  data::Drive drive_;
  std::string dir_;
  std::unique_ptr<prep::Segmenter> segmenter_;
};

// L per frame from prep.lanes = culane:DIR (DIR/XXXX/%010d.lines.txt); nullopt for detect.
std::optional<prep::FrameLanes> culane_lanes(const prep::PrepConfig& prep, const data::Drive& drive, int frame) {
  const std::string dir = spec_arg(prep.lanes, "culane");
  if (dir.empty()) {
    if (prep.lanes != "detect") throw Error("prep.lanes: '" + prep.lanes + "' is not detect | culane:DIR");
    return std::nullopt;
  }
  const std::string path = dir + "/" + drive.id + "/" + frame_name(frame) + ".lines.txt";
  if (!file_exists(path)) {
    if (prep.lane.missing == "error")
      throw Error(path, 0, "lane file of frame " + std::to_string(frame) +
                               " not found (prep.lane.missing=empty reads it as no lanes)");
    return prep::FrameLanes{};
  }
  return prep::lanes_from_culane(data::parse_culane_lines(read_file(path), path), drive.image_width,
                                 drive.image_height, prep.lane);
}

void add_times(StageTimes& sum, const StageTimes& t) {
  sum.resize_ms += t.resize_ms;
  sum.flow_ms += t.flow_ms;
  sum.lanes_ms += t.lanes_ms;
  sum.frame_backbone_ms += t.frame_backbone_ms;
  sum.flow_backbone_ms += t.flow_backbone_ms;
  sum.semantic_backbone_ms += t.semantic_backbone_ms;
  sum.clip_ms += t.clip_ms;
  sum.roi_ms += t.roi_ms;
  sum.lstm_ms += t.lstm_ms;
  sum.gather_ms += t.gather_ms;
  sum.heads_ms += t.heads_ms;
  sum.total_ms += t.total_ms;
  sum.objects += t.objects;
  sum.roi_computed += t.roi_computed;
}

StageTimes divided(StageTimes t, int n) {
  if (n <= 0) return t;
  const double d = n;
  for (double* v : {&t.resize_ms, &t.flow_ms, &t.lanes_ms, &t.frame_backbone_ms, &t.flow_backbone_ms,
                    &t.semantic_backbone_ms, &t.clip_ms, &t.roi_ms, &t.lstm_ms, &t.gather_ms, &t.heads_ms, &t.total_ms})
    *v /= d;
  t.objects = static_cast<int>(t.objects / d + 0.5);
  t.roi_computed = static_cast<int>(t.roi_computed / d + 0.5);
  return t;
}

// A baseline's result of frame f (a frame without boxes has no objects).
FrameResult baseline_frame(const std::map<int, FrameResult>& results, int f) {
  auto it = results.find(f);
  if (it != results.end()) return it->second;
  FrameResult r;
  r.frame = f;
  return r;
}

}  // namespace

LoadedModel load_model(const std::string& run_dir, const ExperimentConfig& config,
                       const std::vector<std::string>& overrides) {
  LoadedModel out;
  if (run_dir.empty()) {
    out.config = config;
    for (const auto& o : overrides) apply_override(out.config, o);
    if (train::is_box_baseline(out.config.model))
      throw Error("predict: a box-level baseline (model.kind=" + out.config.model.kind +
                  ") has no untrained form: give --run RUN of a trained baseline");
    torch::manual_seed(out.config.train.seed);
    out.net = model::ImportanceNet(out.config.model);
  } else {
    const std::string config_file = run_dir + "/config.yaml";
    if (!file_exists(config_file))
      throw Error(config_file, 0, "not found: expected a run folder made by `toi train` (config.yaml + checkpoint.pt)");
    out.config = load_config(config_file);
    for (const auto& o : overrides) apply_override(out.config, o);
    out.run_dir = run_dir;
    if (train::is_box_baseline(out.config.model)) {
      out.box_baseline = true;
      out.checkpoint = train::box_model_path(run_dir);
      if (!file_exists(out.checkpoint))
        throw Error(out.checkpoint, 0, "not found: the baseline run has not been trained yet");
      return out;
    }
    out.checkpoint = train::checkpoint_path(run_dir);
    if (!file_exists(out.checkpoint))
      throw Error(out.checkpoint, 0, "not found: the run has no checkpoint yet (train it first)");
    out.net = model::ImportanceNet(out.config.model);
    model::load_checkpoint(out.checkpoint, *out.net);
  }
  out.net->eval();
  return out;
}

PredictSummary predict(const PredictRequest& request, LoadedModel& model) {
  const ExperimentConfig& config = model.config;
  PredictSummary summary;
  if (request.out_dir.empty()) throw Error("predict: an output folder is required (--out DIR)");

  // ---- inputs, all checked before anything is computed ----
  data::Drive drive = open_drive_folder(request.drive_dir, &summary.has_oxts);
  if (!summary.has_oxts)
    spdlog::warn("{}: no oxts/data: yaw rate E = 0 (straight) at every frame", request.drive_dir);
  const BoxesFile boxes = read_boxes_file(request.boxes_file, request.boxes_format);
  check_boxes_match_drive(boxes, drive.num_frames, drive.id);
  if (request.png_frame >= drive.num_frames)
    throw Error("--png-frame " + std::to_string(request.png_frame) + " is beyond the drive's " +
                std::to_string(drive.num_frames) + " frames");

  std::unique_ptr<StreamingEstimator> estimator;
  std::map<int, FrameResult> baseline;  // model.box_baseline: every frame's result, from the boxes
  if (model.box_baseline)
    baseline = box_baseline_frames(config, model.run_dir, drive, boxes);
  else
    estimator = std::make_unique<StreamingEstimator>(model.net, config.data, config.prep, config.infer);
  std::unique_ptr<SemanticSource> semantic;
  if (estimator && estimator->needs_semantic()) semantic = std::make_unique<SemanticSource>(config.prep, drive);
  std::unique_ptr<VideoSink> video;
  if (!request.video_path.empty()) video = std::make_unique<VideoSink>(request.video_path, config.infer.video_fps);

  int png_frame = request.png_frame;
  if (png_frame < 0) {
    size_t most = 0;
    png_frame = 0;
    for (const auto& [f, list] : boxes.frames)
      if (list.size() > most) most = list.size(), png_frame = f;
  }

  std::vector<FrameResult> results;
  StageTimes sum;
  int scored_frames = 0;
  double total_ms = 0;
  cv::Mat png_image;
  ProgressBar bar("predict " + drive.id, drive.num_frames, "frames", request.progress);
  for (int f = 0; f < drive.num_frames; ++f) {
    StreamFrame in;
    in.rgb = prep::read_rgb(drive.image_path(f));  // toi::Error naming a corrupt PNG
    if (in.rgb.cols != drive.image_width || in.rgb.rows != drive.image_height)
      throw Error(drive.image_path(f), 0,
                  "is " + std::to_string(in.rgb.cols) + "x" + std::to_string(in.rgb.rows) + ", frame 0 is " +
                      std::to_string(drive.image_width) + "x" + std::to_string(drive.image_height) +
                      " (expected every frame of a drive to have one size)");
    in.objects = boxes.at(f);
    in.yaw_rate_deg_s = drive.yaw_rate_deg_s[f];
    in.lanes = culane_lanes(config.prep, drive, f);
    if (semantic && !in.objects.empty()) in.semantic = semantic->image(f, in.rgb);
    FrameResult r = estimator ? estimator->push(in) : baseline_frame(baseline, f);
    if (estimator) total_ms += estimator->last_times().total_ms;
    if (estimator && !r.objects.empty()) {
      add_times(sum, estimator->last_times());
      ++scored_frames;
    }
    summary.skipped += static_cast<int64_t>(r.skipped_tracks.size());
    if (video || f == png_frame) {
      cv::Mat bgr;
      cv::cvtColor(in.rgb, bgr, cv::COLOR_RGB2BGR);
      cv::Mat annotated = draw_frame(bgr, r, r.lanes, config.infer);
      if (video) video->write(annotated);
      if (f == png_frame) png_image = annotated;
    }
    for (const auto& o : r.objects) {
      ++summary.rows;
      summary.important += o.important;
    }
    results.push_back(std::move(r));
    bar.advance();
  }
  bar.finish();

  // ---- outputs ----
  make_dirs(request.out_dir);
  summary.frames = drive.num_frames;
  summary.mean = divided(sum, scored_frames);
  summary.ms_per_frame = drive.num_frames > 0 ? total_ms / drive.num_frames : 0;
  summary.jsonl = request.out_dir + "/predictions.jsonl";
  summary.csv = request.out_dir + "/predictions.csv";
  write_jsonl(summary.jsonl, results);
  write_csv(summary.csv, results);
  summary.png = request.out_dir + "/frame_" + frame_name(png_frame) + ".png";
  std::vector<uchar> bytes;
  if (!cv::imencode(".png", png_image, bytes)) throw Error(summary.png, 0, "cannot encode the PNG");
  atomic_write(summary.png, std::string(bytes.begin(), bytes.end()));
  atomic_write(request.out_dir + "/config.yaml", to_yaml(config));
  if (video) {
    video->close();
    summary.video = request.video_path;
    summary.video_frames = count_video_frames(request.video_path);
    if (summary.video_frames != drive.num_frames)
      throw Error(request.video_path, 0,
                  "OpenCV reads back " + std::to_string(summary.video_frames) + " frames, " +
                      std::to_string(drive.num_frames) + " were written");
  }
  return summary;
}

PredictSummary run_predict(const std::string& run_dir, const ExperimentConfig& config,
                           const std::vector<std::string>& overrides, const PredictRequest& request) {
  LoadedModel model = load_model(run_dir, config, overrides);
  at::set_num_threads(std::max(1, model.config.train.threads));
  return predict(request, model);
}

}  // namespace toi::infer
