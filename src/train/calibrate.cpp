#include "train/calibrate.h"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <numeric>
#include <set>

#include "core/error.h"
#include "core/fs.h"
#include "eval/bootstrap.h"
#include "model/importance_net.h"
#include "model/int8_backbone.h"
#include "model/weights.h"
#include "run/batch_builder.h"
#include "run/int8_calibration.h"
#include "run/run_folder.h"
#include "train/evaluate_run.h"

namespace toi::train {
namespace {

// End frames of `count` training clips evenly spaced over the split (first and last included).
std::vector<std::pair<std::string, int>> calibration_frames(const std::vector<data::Clip>& clips, int count) {
  std::vector<std::pair<std::string, int>> frames;
  std::set<std::pair<std::string, int>> seen;
  const size_t n = clips.size();
  for (int i = 0; i < count && n > 0; ++i) {
    const size_t at = count == 1 ? 0 : static_cast<size_t>(static_cast<double>(i) * (n - 1) / (count - 1) + 0.5);
    std::pair<std::string, int> key{clips[at].drive_id, clips[at].end_frame};
    if (seen.insert(key).second) frames.push_back(key);
  }
  return frames;
}

// Scores `split` of the run with fp32 and with int8 backbones (the file just written).
CheckResult check_int8(const ExperimentConfig& config, const CalibrateRequest& request) {
  EvalRequest eval_request;
  eval_request.run_dir = request.run_dir;
  eval_request.sources = request.sources;
  eval_request.split = request.check;
  eval_request.write_outputs = false;
  CheckResult r;
  r.split = request.check;
  r.full_range = model::int8_full_range();
  ExperimentConfig fp32 = config, int8 = config;
  fp32.model.precision = "fp32";
  int8.model.precision = "int8";
  const EvalRunResult scored_fp32 = evaluate_run(fp32, eval_request), scored_int8 = evaluate_run(int8, eval_request);
  const auto& a = scored_fp32.objects;
  const auto& b = scored_int8.objects;
  std::vector<double> deviation;
  for (size_t i = 0; i < a.size(); ++i) deviation.push_back(std::abs(a[i].score - b[i].score));
  r.objects = static_cast<int64_t>(a.size());
  r.ap_fp32 = scored_fp32.evaluation.overall.ap;
  r.ap_int8 = scored_int8.evaluation.overall.ap;
  r.drives = static_cast<int>(scored_fp32.drives.size());
  eval::BootstrapOptions options;
  options.resamples = std::max(1000, config.eval.bootstrap);
  options.seed = static_cast<uint64_t>(config.eval.bootstrap_seed);
  r.difference_ci = eval::bootstrap_ap_difference_ci(b, a, options);
  r.max_score_deviation = *std::max_element(deviation.begin(), deviation.end());
  r.p99_score_deviation = eval::percentile(deviation, 0.99);
  r.mean_score_deviation = std::accumulate(deviation.begin(), deviation.end(), 0.0) / deviation.size();
  return r;
}

}  // namespace

std::string check_json(const CheckResult& c) {
  nlohmann::ordered_json j;
  j["split"] = c.split;
  j["drives"] = c.drives;
  j["objects"] = c.objects;
  j["activations"] = c.full_range ? "8-bit" : "7-bit";
  j["ap_fp32"] = c.ap_fp32;
  j["ap_int8"] = c.ap_int8;
  j["ap_difference"] = c.ap_int8 - c.ap_fp32;
  j["difference_ci95"] = {c.difference_ci.lo, c.difference_ci.hi};
  j["score_deviation"] = {{"max", c.max_score_deviation}, {"p99", c.p99_score_deviation}, {"mean", c.mean_score_deviation}};
  return j.dump(2);
}

CalibrateSummary calibrate_run(const ExperimentConfig& config, const CalibrateRequest& request) {
  const auto start = std::chrono::steady_clock::now();
  if (request.frames < 1) throw Error("toi calibrate: --frames must be at least 1");
  if (run::is_clip_scored(config.model))
    throw Error(request.run_dir, 0, "a box-level baseline or ensemble has no backbones to calibrate");
  const std::string ckpt = run::checkpoint_path(request.run_dir);
  if (!file_exists(ckpt)) throw Error(ckpt, 0, "no checkpoint: train the run first (`toi train --out RUN`)");
  if (request.sources.cache_dir.empty())
    throw Error("toi calibrate: give --cache DIR (made by `toi prepare`): the backbones read its images");
  RunData data = load_run_data(config, request.sources, request.run_dir + "/split.txt");
  const auto frames = calibration_frames(data.train_clips, request.frames);
  model::ModelConfig fp32 = config.model;
  fp32.precision = "fp32";  // ranges of the fp32 graph, whatever the run will be scored in
  model::ImportanceNet net(fp32);
  model::load_checkpoint(ckpt, *net);
  const run::BatchBuilder builder(fp32, data.drives, data.cache.get());
  const run::Int8Calibration calibration = run::calibrate_backbones(net, builder, frames);
  CalibrateSummary s;
  s.path = run::calibration_path(request.run_dir);
  run::write_calibration(s.path, calibration);
  s.images = static_cast<int>(frames.size());
  s.backbones = static_cast<int>(calibration.ranges.size());
  if (!request.check.empty()) s.check = check_int8(config, request);
  s.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return s;
}

}  // namespace toi::train
