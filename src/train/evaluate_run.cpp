#include "train/evaluate_run.h"

#include <nlohmann/json.hpp>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <chrono>

#include "core/error.h"
#include "core/fs.h"
#include "data/dataset.h"
#include "model/importance_net.h"
#include "model/weights.h"
#include "train/batch_builder.h"
#include "train/pr_plot.h"
#include "train/scoring.h"
#include "train/trainer.h"

namespace toi::train {
namespace {

nlohmann::ordered_json metrics_json(const eval::Metrics& m) {
  nlohmann::ordered_json j;
  j["ap"] = m.ap;  // NaN -> null
  j["f1"] = m.f1;
  j["acc"] = m.accuracy;
  j["precision"] = m.precision;
  j["recall"] = m.recall;
  j["objects"] = m.objects;
  j["positives"] = m.positives;
  j["tp"] = m.confusion.tp;
  j["fp"] = m.confusion.fp;
  j["tn"] = m.confusion.tn;
  j["fn"] = m.confusion.fn;
  return j;
}

std::string model_summary(const model::ModelConfig& m) {
  if (m.image_free) return "image-free (box geometry, lanes, E)";
  std::string s;
  auto add = [&](bool on, const char* name) {
    if (on) s += (s.empty() ? "" : ", ") + std::string(name);
  };
  add(m.use_spatial, "spatial");
  add(m.use_temporal, "temporal");
  if (m.use_disg && m.use_spatial)
    s += std::string(", DISG (") + (m.use_semantics ? "semantics" : "no semantics") + ", " +
         (m.use_intention ? "intention" : "no intention") + ")";
  if (m.use_trg)
    s += std::string(", TRG (") + (m.use_interaction ? "interaction" : "no interaction") + ", " +
         (m.use_weighting ? "weighting " + m.gate : std::string("no weighting")) + ")";
  add(m.use_geometry, "geometry stream");
  return s + "; input " + std::to_string(m.input_size) + ", backbone width " +
         std::to_string(m.backbone_width);
}

}  // namespace

ExperimentConfig run_config(const std::string& run_dir,
                            const std::vector<std::string>& overrides) {
  ExperimentConfig config = load_config(run_dir + "/config.yaml");
  for (const auto& o : overrides) apply_override(config, o);
  return config;
}

std::string evaluation_json(const eval::Evaluation& e, const std::string& split) {
  nlohmann::ordered_json j = metrics_json(e.overall);
  j["threshold"] = e.threshold;
  j["split"] = split;
  nlohmann::ordered_json per;
  for (const auto& [drive, m] : e.per_drive) per[drive] = metrics_json(m);
  j["per_drive"] = per;
  return j.dump(2);
}

EvalRunResult evaluate_run(const ExperimentConfig& config, const EvalRequest& request) {
  if (request.split != "train" && request.split != "test" && request.split != "all")
    throw Error("eval: --split must be train, test or all, got '" + request.split + "'");
  at::set_num_threads(config.train.threads);
  const std::string ckpt = checkpoint_path(request.run_dir);
  if (!file_exists(ckpt))
    throw Error(ckpt, 0, "no checkpoint: train the run first (`toi train --out RUN`)");

  model::ImportanceNet net(config.model);
  model::load_checkpoint(ckpt, *net);
  net->eval();

  EvalRunResult result;
  std::vector<data::Drive> drives;
  std::vector<data::Clip> clips;
  std::unique_ptr<prep::PreparedCache> cache;
  if (request.split == "all") {
    drives = data::load_drives(request.sources.annotations_dir, request.sources.raw_dir,
                               config.data);
    for (const auto& d : drives)
      for (auto& c : data::build_clips(d, config.data))
        if (!c.objects.empty()) clips.push_back(std::move(c));
    if (!request.sources.cache_dir.empty())
      cache = std::make_unique<prep::PreparedCache>(
          prep::PreparedCache::open(request.sources.cache_dir));
  } else {
    RunData run = load_run_data(config, request.sources, request.run_dir + "/split.txt");
    drives = std::move(run.drives);
    clips = std::move(request.split == "train" ? run.train_clips : run.test_clips);
    cache = std::move(run.cache);
  }
  if (clips.empty()) throw Error(request.sources.annotations_dir, 0, "no clip with objects to score");
  for (const auto& c : clips)
    if (result.drives.empty() || result.drives.back() != c.drive_id) result.drives.push_back(c.drive_id);
  std::sort(result.drives.begin(), result.drives.end());
  result.drives.erase(std::unique(result.drives.begin(), result.drives.end()), result.drives.end());

  BatchBuilder builder(config.model, drives, cache.get());
  const InputNeeds needs = input_needs(net);
  if ((needs.frames || needs.semantic) && !cache)
    throw Error("eval: this model reads images; give --cache DIR (made by `toi prepare`)");
  std::unique_ptr<BackboneMapCache> maps;
  if (needs.frames || needs.semantic) {
    BackboneCacheOptions options;
    options.memory_mb = config.train.feature_cache_mb;
    // A frozen run's disk maps were made by these very backbones (the folder is keyed by their
    // weights hash), so they are reused; otherwise maps live in memory for this evaluation.
    if (config.train.backbone_mode == "frozen" && config.train.feature_cache == "disk")
      options.disk_dir = config.train.feature_cache_dir.empty()
                             ? request.run_dir + "/backbone_maps"
                             : config.train.feature_cache_dir;
    maps = std::make_unique<BackboneMapCache>(net, builder, options);
  }

  ScoringOptions options;
  options.batch_size = config.train.batch_size;
  options.progress = request.progress;
  options.label = "eval " + request.split;
  const auto start = std::chrono::steady_clock::now();
  result.objects = score_clips(net, builder, pointers(clips), maps.get(), options);
  result.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  result.clips = static_cast<int64_t>(clips.size());
  result.evaluation = eval::evaluate(result.objects, config.eval.threshold);

  if (!request.write_outputs) return result;
  result.out_dir = !request.out_dir.empty() ? request.out_dir
                   : request.split == "test" ? request.run_dir + "/eval"
                                             : request.run_dir + "/eval-" + request.split;
  make_dirs(result.out_dir);
  atomic_write(result.out_dir + "/scores.csv", eval::scores_csv(result.objects));
  atomic_write(result.out_dir + "/metrics.json",
               evaluation_json(result.evaluation, request.split) + "\n");
  eval::ReportInfo info;
  info.run = request.run_dir;
  info.config_name = config.name;
  info.dataset = config.data.format;
  info.annotations = request.sources.annotations_dir;
  info.split = request.split;
  info.split_kind = request.split == "all" ? "no" : config.data.split;
  info.drives = result.drives;
  info.model_summary = model_summary(config.model);
  info.scores_csv = "scores.csv";
  if (config.eval.pr_curve) {
    std::vector<double> scores;
    std::vector<int> labels;
    for (const auto& o : result.objects) {
      scores.push_back(o.score);
      labels.push_back(o.label);
    }
    PrCurveSeries series{config.name + " (" + request.split + ")", eval::pr_curve(scores, labels),
                         result.evaluation.overall.ap};
    write_pr_curve_png(result.out_dir + "/pr_curve.png", {series},
                       "Precision-recall, " + std::to_string(result.evaluation.overall.objects) +
                           " objects");
    info.pr_curve_png = "pr_curve.png";
  }
  atomic_write(result.out_dir + "/report.md", eval::markdown_report(result.evaluation, info));
  return result;
}

}  // namespace toi::train
