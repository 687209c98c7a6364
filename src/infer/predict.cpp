#include "infer/predict.h"

#include "infer/precision.h"
#include "run/int8_calibration.h"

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
#include <optional>
#include <set>

#include "core/error.h"
#include "core/fs.h"
#include "core/progress.h"
#include "core/text.h"
#include "data/parsers.h"
#include "eval/box_matching.h"
#include "track/tracker.h"
#include "infer/box_baseline_frames.h"
#include "run/explain.h"
#include "run/run_scoring.h"
#include "infer/boxes_file.h"
#include "infer/camera_motion.h"
#include "infer/detect_frames.h"
#include "infer/draw.h"
#include "infer/drive_folder.h"
#include "infer/frame_source.h"
#include "infer/writers.h"
#include "model/weights.h"
#include "prep/flow.h"
#include "prep/lanes.h"
#include "prep/semantic.h"
#include "prep/torchscript_segmenter.h"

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
  for (const auto& [name, field] : stage_ms_fields()) sum.*field += t.*field;
  sum.objects += t.objects;
  sum.roi_computed += t.roi_computed;
}

StageTimes divided(StageTimes t, int n) {
  if (n <= 0) return t;
  const double d = n;
  for (const auto& [name, field] : stage_ms_fields()) t.*field /= d;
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
                       const std::vector<std::string>& overrides, const std::string& precision) {
  LoadedModel out;
  if (run_dir.empty()) {
    out.config = config;
    for (const auto& o : overrides) apply_override(out.config, o);
    if (run::is_clip_scored(out.config.model))
      throw Error("predict: a box-level baseline (model.kind=" + out.config.model.kind +
                  ") has no untrained form: give --run RUN of a trained baseline");
    const PrecisionChoice chosen = choose_precision(precision, out.config, "");
    if (chosen.backbones == "int8") throw Error("--precision int8 needs --run RUN (calibrated by `toi calibrate`)");
    apply_precision(chosen, out.config);
    out.precision = chosen.reason;
    torch::manual_seed(out.config.train.seed);
    out.net = model::ImportanceNet(out.config.model);
  } else {
    const std::string config_file = run_dir + "/config.yaml";
    if (!file_exists(config_file))
      throw Error(config_file, 0, "not found: expected a run folder made by `toi train` (config.yaml + checkpoint.pt)");
    out.config = load_config(config_file);
    for (const auto& o : overrides) apply_override(out.config, o);
    out.run_dir = run_dir;
    out.calibration = run::open_calibration(out.config, run_dir);
    if (run::is_clip_scored(out.config.model)) {
      out.box_baseline = true;
      out.checkpoint = run::trained_state_path(run_dir, out.config.model);
      if (!file_exists(out.checkpoint))
        throw Error(out.checkpoint, 0, "not found: the baseline run has not been trained yet");
      return out;
    }
    out.checkpoint = run::checkpoint_path(run_dir);
    if (!file_exists(out.checkpoint))
      throw Error(out.checkpoint, 0, "not found: the run has no checkpoint yet (train it first)");
    const PrecisionChoice chosen = choose_precision(precision, out.config, run_dir);
    apply_precision(chosen, out.config);
    out.precision = chosen.reason;
    out.net = model::ImportanceNet(out.config.model);
    model::load_checkpoint(out.checkpoint, *out.net);
    run::install_backbone_precision(out.net, run_dir);
    if (file_exists(run_dir + "/cue_reference.json")) out.cue_reference = run::read_cue_reference(run_dir);
  }
  out.net->eval();
  return out;
}

std::unique_ptr<StreamingEstimator> make_estimator(const LoadedModel& model) {
  auto estimator = std::make_unique<StreamingEstimator>(model.net, model.config.data, model.config.prep, model.config.infer);
  if (model.cue_reference) estimator->set_cue_reference(*model.cue_reference);
  if (model.calibration) estimator->set_calibration(*model.calibration);
  estimator->set_threshold(model.config.eval.threshold);
  return estimator;
}

namespace {

// Everything predict() reads, checked before anything is computed.
struct PredictInputs {
  FrameSource frames;  // drive.yaw_rate_deg_s: the resolved E of every frame
  BoxesFile boxes;
  int png_frame = 0;
  std::string yaw_source;
  std::vector<data::Detection> detections;  // with detections or a detector: the tracker's input
  std::vector<data::MotRow> tracks;         // ... and what the tracker made of them
  std::optional<YawRates> yaw;              // resolved for the tracker (track.camera_motion=yaw): reused
};

// The detections of each frame as a boxes file without ids (what the yaw estimate masks).
BoxesFile detection_boxes(const std::vector<data::Detection>& detections) {
  BoxesFile boxes;
  boxes.format = "detections";
  for (const auto& d : detections) {
    boxes.frames[d.frame].push_back({-1, d.box, -1});
    boxes.last_frame = std::max(boxes.last_frame, d.frame);
  }
  return boxes;
}

// The camera's motion per frame for the tracker (track.camera_motion): none; from the frames'
// background outside the detections; or from the yaw rates of the request's yaw source.
std::vector<track::CameraMotion> camera_motions(const PredictRequest& request, const ExperimentConfig& config,
                                                PredictInputs& in) {
  const std::string& mode = config.track.camera_motion;
  if (mode == "frames") return background_motions(in.frames, in.detections, config.prep.ego, request.progress);
  if (mode != "yaw") return {};
  in.yaw = resolve_yaw_rates(request.yaw, in.frames, detection_boxes(in.detections), config.prep.ego,
                             config.model.beta, request.progress);
  return yaw_motions(in.yaw->deg_s, in.frames.fps, focal_or_kitti(config.track.focal_px, in.frames.drive.image_width));
}

// The boxes to score: a file of tracks, or the tracks the online tracker makes of detections
// (a file of them, or an ONNX detector run over the frames first).
BoxesFile open_boxes(const PredictRequest& request, const ExperimentConfig& config, PredictInputs& in) {
  const int ways = !request.boxes_file.empty() + !request.detections_file.empty() + !request.detector_model.empty();
  if (ways != 1)
    throw Error("predict: give the boxes one way: tracked boxes (--boxes), detections (--detections) or a "
                "detector (--detector)");
  if (!request.boxes_file.empty()) return read_boxes_file(request.boxes_file, request.boxes_format);
  const std::string origin = request.detector_model.empty() ? request.detections_file : request.detector_model;
  in.detections = request.detector_model.empty()
                      ? data::parse_detections(read_file(request.detections_file), request.detections_file,
                                               request.detections_format)
                      : detect_frames(in.frames, request.detector_model, config.detect, request.progress);
  track::TrackConfig tracking = config.track;
  if (!(tracking.fps > 0)) tracking.fps = in.frames.fps;  // the per-second keys at the frames' own rate
  track::TrackStats stats;
  in.tracks = track::track_detections(in.detections, tracking, camera_motions(request, config, in), &stats);
  if (const std::string w = track::report_score_warning(stats, tracking); !w.empty()) spdlog::warn("{}", w);
  return boxes_from_tracks(origin, in.tracks);
}

PredictInputs open_inputs(const PredictRequest& request, const ExperimentConfig& config) {
  if (request.drive_dir.empty() == request.video_in.empty())
    throw Error("predict: give the frames one way: a KITTI drive folder (--raw) or a video file (--video)");
  PredictInputs in{request.video_in.empty() ? FrameSource::open_folder(request.drive_dir)
                                            : FrameSource::open_video(request.video_in),
                   BoxesFile{}, 0, {}, {}, {}, std::nullopt};  // every field: -Wmissing-field-initializers
  in.boxes = open_boxes(request, config, in);
  data::Drive& drive = in.frames.drive;
  check_boxes_match_drive(in.boxes, drive.num_frames, drive.id);
  if (request.png_frame >= drive.num_frames)
    throw Error("--png-frame " + std::to_string(request.png_frame) + " is beyond the drive's " +
                std::to_string(drive.num_frames) + " frames");
  // Resolved once: the tracker's camera motion may have read (or estimated) them already.
  YawRates yaw = in.yaw ? std::move(*in.yaw)
                        : resolve_yaw_rates(request.yaw, in.frames, in.boxes, config.prep.ego, config.model.beta,
                                            request.progress);
  drive.yaw_rate_deg_s = std::move(yaw.deg_s);
  in.yaw_source = yaw.source;
  in.png_frame = request.png_frame;
  if (in.png_frame < 0) {  // the frame with the most objects
    size_t most = 0;
    in.png_frame = 0;
    for (const auto& [f, list] : in.boxes.frames)
      if (list.size() > most) most = list.size(), in.png_frame = f;
  }
  return in;
}

// Scores one frame after another: the streaming estimator (each track's score smoothed over its
// past by model.smooth, then calibrated, in the estimator), or the precomputed results of a
// clip-scored run (a box-level baseline or an ensemble: run/run_scoring.h, smoothed there, then
// calibrated). Either way by the run's calibration that load_model opened.
class FrameScorer {
 public:
  FrameScorer(LoadedModel& model, const data::Drive& drive, const BoxesFile& boxes) : config_(model.config) {
    if (model.box_baseline) {
      baseline_ = box_baseline_frames(config_, model.run_dir, drive, boxes, model.calibration);
      return;
    }
    estimator_ = make_estimator(model);
    if (estimator_->needs_semantic()) semantic_ = std::make_unique<SemanticSource>(config_.prep, drive);
  }

  FrameResult score(int f, const cv::Mat& rgb, const data::Drive& drive, const BoxesFile& boxes) {
    if (!estimator_) return baseline_frame(baseline_, f);
    StreamFrame in;
    in.rgb = rgb;
    in.objects = boxes.at(f);
    in.yaw_rate_deg_s = drive.yaw_rate_deg_s[f];
    in.lanes = culane_lanes(config_.prep, drive, f);
    if (semantic_ && !in.objects.empty()) in.semantic = semantic_->image(f, in.rgb);
    FrameResult r = estimator_->push(in);
    total_ms_ += estimator_->last_times().total_ms;
    if (!r.objects.empty()) {
      add_times(sum_, estimator_->last_times());
      ++scored_frames_;
    }
    return r;
  }

  double total_ms() const { return total_ms_; }
  StageTimes mean_times() const { return divided(sum_, scored_frames_); }

 private:
  const ExperimentConfig& config_;
  std::unique_ptr<StreamingEstimator> estimator_;
  std::unique_ptr<SemanticSource> semantic_;
  std::map<int, FrameResult> baseline_;  // box-level baseline: every frame's result
  StageTimes sum_;
  int scored_frames_ = 0;
  double total_ms_ = 0;
};

void write_png(const std::string& path, const cv::Mat& image) {
  std::vector<uchar> bytes;
  if (!cv::imencode(".png", image, bytes)) throw Error(path, 0, "cannot encode the PNG");
  atomic_write(path, std::string(bytes.begin(), bytes.end()));
}

void finish_video(VideoSink& video, const std::string& path, int frames, PredictSummary& summary) {
  video.close();
  summary.video = path;
  summary.video_frames = count_video_frames(path);
  if (summary.video_frames != frames)
    throw Error(path, 0,
                "OpenCV reads back " + std::to_string(summary.video_frames) + " frames, " + std::to_string(frames) +
                    " were written");
}

// OUT/tracks.txt: the tracker's output, when the boxes came from detections; and
// OUT/detections.txt, what the detector found, when it ran here.
void write_tracks(const PredictRequest& request, const PredictInputs& in, PredictSummary& summary) {
  if (request.detections_file.empty() && request.detector_model.empty()) return;
  summary.tracks = request.out_dir + "/tracks.txt";
  atomic_write(summary.tracks, track::mot_track_rows(in.tracks));
  std::set<int> ids;
  for (const auto& r : in.tracks) ids.insert(r.track_id);
  summary.tracks_made = static_cast<int>(ids.size());
  if (request.detector_model.empty()) return;
  summary.detections = request.out_dir + "/detections.txt";
  atomic_write(summary.detections, data::mot_detection_rows(in.detections));
}

// The scores matched to the drive's TOI annotation by box (eval/box_matching.h): AP, and
// OUT/truth_scores.csv when there is an output folder.
void score_against_truth(const PredictRequest& request, const std::string& drive_id,
                         const std::vector<FrameResult>& results, PredictSummary& summary) {
  std::vector<eval::FrameBox> truth, predicted;
  for (const auto& row : data::parse_toi(read_file(request.truth_file), request.truth_file))
    truth.push_back({row.frame, row.obj_id, row.box.x1, row.box.y1, row.box.x2, row.box.y2, row.label, 0});
  for (const auto& r : results)
    for (const auto& o : r.objects)
      predicted.push_back({r.frame, o.track_id, o.box.x1, o.box.y1, o.box.x2, o.box.y2, 0, o.score});
  eval::MatchCounts counts;
  const auto scored =
      eval::match_to_ground_truth(drive_id.empty() ? "drive" : drive_id, truth, predicted, 0.5, &counts);
  summary.truth_ap = eval::evaluate(scored, 0.5).overall.ap;
  summary.truth_objects = static_cast<int64_t>(truth.size());
  summary.truth_missed = counts.missed;
  summary.truth_false_alarms = counts.unmatched;
  if (request.out_dir.empty()) return;
  summary.truth_csv = request.out_dir + "/truth_scores.csv";
  atomic_write(summary.truth_csv, eval::scores_csv(scored));
}

}  // namespace

PredictSummary predict(const PredictRequest& request, LoadedModel& model) {
  const ExperimentConfig& config = model.config;
  PredictInputs in = open_inputs(request, config);
  const data::Drive& drive = in.frames.drive;
  PredictSummary summary;
  summary.yaw_source = in.yaw_source;
  summary.has_oxts = in.yaw_source != "none";
  summary.drive_id = drive.id;
  FrameScorer scorer(model, drive, in.boxes);
  std::unique_ptr<VideoSink> video;
  if (!request.video_out.empty()) video = std::make_unique<VideoSink>(request.video_out, config.infer.video_fps);

  // ---- every frame: score, draw ----
  std::vector<FrameResult> results;
  cv::Mat png_image;
  ProgressBar bar("predict " + drive.id, drive.num_frames, "frames", request.progress);
  for (int f = 0; f < drive.num_frames; ++f) {
    const cv::Mat rgb = in.frames.read(f);
    FrameResult r = scorer.score(f, rgb, drive, in.boxes);
    summary.skipped += static_cast<int64_t>(r.skipped_tracks.size());
    if (video || (f == in.png_frame && !request.out_dir.empty())) {
      cv::Mat bgr;
      cv::cvtColor(rgb, bgr, cv::COLOR_RGB2BGR);
      cv::Mat annotated = draw_frame(bgr, r, r.lanes, config.infer);
      if (video) video->write(annotated);
      if (f == in.png_frame) png_image = annotated;
    }
    for (const auto& o : r.objects) {
      ++summary.rows;
      summary.important += o.important;
    }
    results.push_back(std::move(r));
    bar.advance();
  }
  bar.finish();
  summary.frames = drive.num_frames;
  summary.mean = scorer.mean_times();
  summary.ms_per_frame = drive.num_frames > 0 ? scorer.total_ms() / drive.num_frames : 0;

  // ---- outputs ----
  if (!request.out_dir.empty()) {
    make_dirs(request.out_dir);
    summary.jsonl = request.out_dir + "/predictions.jsonl";
    summary.csv = request.out_dir + "/predictions.csv";
    write_jsonl(summary.jsonl, results);
    write_csv(summary.csv, results);
    summary.png = request.out_dir + "/frame_" + frame_name(in.png_frame) + ".png";
    write_png(summary.png, png_image);
    atomic_write(request.out_dir + "/config.yaml", to_yaml(config));
    write_tracks(request, in, summary);
  }
  if (!request.truth_file.empty()) score_against_truth(request, drive.id, results, summary);
  if (video) finish_video(*video, request.video_out, drive.num_frames, summary);
  if (request.keep_results) summary.results = std::move(results);
  return summary;
}

PredictSummary run_predict(const std::string& run_dir, const ExperimentConfig& config,
                           const std::vector<std::string>& overrides, const PredictRequest& request) {
  LoadedModel model = load_model(run_dir, config, overrides, request.precision);
  if (request.progress && !model.precision.empty())
    spdlog::info("precision: backbones {}, heads {} ({})", model.config.model.precision,
                 model.config.infer.heads_precision, model.precision);
  at::set_num_threads(std::max(1, model.config.train.threads));
  return predict(request, model);
}

}  // namespace toi::infer
