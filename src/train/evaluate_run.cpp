#include "train/evaluate_run.h"

#include <ATen/Parallel.h>
#include <nlohmann/json.hpp>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>

#include "core/error.h"
#include "core/fs.h"
#include "core/text.h"
#include "data/dataset.h"
#include "data/rule_labels.h"
#include "eval/per_rule.h"
#include "eval/bootstrap.h"
#include "train/baseline_run.h"
#include "train/ensemble_run.h"
#include "train/pr_plot.h"
#include "run/explain.h"
#include "run/run_scoring.h"
#include "train/trainer.h"

namespace toi::train {
namespace fs = std::filesystem;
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
  if (run::is_box_baseline(m)) return "box-level baseline `" + m.kind + "`";
  if (run::is_ensemble(m)) return "ensemble of " + std::to_string(m.members.size()) + " configs (" + m.combine + ")";
  if (m.kind != "importance_net") return "Table 2 baseline `" + m.kind + "`" + (m.image_free ? " (image-free)" : "");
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

std::string evaluation_json(const eval::Evaluation& e, const std::string& split,
                            const eval::CalibrationReport* calibration) {
  nlohmann::ordered_json j = metrics_json(e.overall);
  j["ap_ci95"] = {e.ap_ci95.lo, e.ap_ci95.hi};  // NaN -> null
  j["ci_resamples"] = e.ap_ci95.resamples;
  j["mean_drive_ap"] = e.mean_drive_ap;
  j["mean_drive_ap_ci95"] = {e.mean_drive_ap_ci95.lo, e.mean_drive_ap_ci95.hi};
  j["ap_drives"] = e.ap_drives;
  j["threshold"] = e.threshold;
  j["split"] = split;
  if (calibration) {
    j["calibration"] = calibration->method;
    j["ece"] = calibration->ece;
    if (calibration->method != "none") j["ece_uncalibrated"] = calibration->ece_uncalibrated;
  }
  nlohmann::ordered_json per;
  for (const auto& [drive, m] : e.per_drive) per[drive] = metrics_json(m);
  j["per_drive"] = per;
  if (!e.per_rule.empty()) {
    nlohmann::ordered_json rules;
    for (const auto& r : e.per_rule) {
      rules[r.rule] = metrics_json(r.metrics);
      rules[r.rule]["ap_ci95"] = {r.ap_ci95.lo, r.ap_ci95.hi};
    }
    j["per_rule"] = rules;
  }
  return j.dump(2);
}

std::vector<std::string> object_rules(const std::vector<eval::ScoredObject>& objects, const std::string& annotations_dir) {
  const std::string dir = data::rules_dir_beside(annotations_dir);
  if (!fs::is_directory(dir)) return {};
  std::map<std::string, data::RuleRows> by_drive;
  for (const auto& o : objects)
    if (!by_drive.count(o.drive_id)) by_drive[o.drive_id] = data::read_rule_rows(dir + "/" + o.drive_id + ".txt");
  std::vector<std::string> rules;
  for (const auto& o : objects) {
    const auto& rows = by_drive.at(o.drive_id);
    const auto it = rows.find(std::make_pair(o.frame, o.obj_id));
    if (it == rows.end())
      throw Error(dir + "/" + o.drive_id + ".txt", 0,
                  "no row for frame " + std::to_string(o.frame) + ", object " + std::to_string(o.obj_id) +
                      " of the annotations (expected the side file toi synth wrote with them)");
    rules.push_back(it->second.rule);
  }
  return rules;
}

namespace {

// The drives and clips a request scores (and the prepared cache, when one is given).
struct EvalData {
  std::vector<data::Drive> drives;
  std::vector<data::Clip> clips;
  std::unique_ptr<prep::PreparedCache> cache;
};

EvalData eval_data(const ExperimentConfig& config, const EvalRequest& request) {
  EvalData d;
  if (request.split == "all") {
    d.drives = data::load_drives(request.sources.annotations_dir, request.sources.raw_dir,
                                 config.data);
    for (const auto& drive : d.drives)
      for (auto& c : data::build_clips(drive, config.data))
        if (!c.objects.empty()) d.clips.push_back(std::move(c));
    if (!request.sources.cache_dir.empty())
      d.cache = std::make_unique<prep::PreparedCache>(
          prep::PreparedCache::open(request.sources.cache_dir));
  } else {
    RunData run = load_run_data(config, request.sources, request.run_dir + "/split.txt");
    d.drives = std::move(run.drives);
    d.clips = std::move(request.split == "train" ? run.train_clips : run.test_clips);
    d.cache = std::move(run.cache);
  }
  if (d.clips.empty())
    throw Error(request.sources.annotations_dir, 0, "no clip with objects to score");
  return d;
}

std::vector<std::string> drive_ids(const std::vector<data::Clip>& clips) {
  std::vector<std::string> ids;
  for (const auto& c : clips)
    if (ids.empty() || ids.back() != c.drive_id) ids.push_back(c.drive_id);
  std::sort(ids.begin(), ids.end());
  ids.erase(std::unique(ids.begin(), ids.end()), ids.end());
  return ids;
}

// eval.reasons: every object's cue attribution and top cue (run/explain.h), and the report of
// them against the rules where the set has rule side files.
void explain_objects(const ExperimentConfig& config, const EvalRequest& request, const EvalData& d,
                     EvalRunResult& result) {
  const run::ExplainedRun explained = run::open_explained_run(config, request.run_dir);
  result.reasons_skipped = run::explain_unsupported(explained);
  if (!result.reasons_skipped.empty()) return;
  const run::RunExplanation e = run::explain_run_clips(explained, d.drives, pointers(d.clips), d.cache.get());
  result.reasons_method = e.method;
  result.reason_names = e.names;
  std::vector<eval::ReasonedObject> reasoned;
  for (size_t i = 0; i < e.objects.size(); ++i) {
    const auto& o = result.objects[i];
    result.reasons.push_back(e.reasons[i]);
    result.attributions.push_back(e.objects[i]);
    reasoned.push_back({o.drive_id, o.label, o.score, result.rules.empty() ? "" : result.rules[i], result.reasons.back()});
  }
  eval::BootstrapOptions options;
  options.resamples = config.eval.bootstrap;
  options.seed = static_cast<uint64_t>(config.eval.bootstrap_seed);
  const auto kind = e.method == "guidance_ablation" ? eval::ReasonKind::kGuidance : eval::ReasonKind::kBoxCues;
  result.reason_report = eval::reason_report(reasoned, kind, config.eval.threshold, options);
}

nlohmann::ordered_json reason_row_json(const eval::ReasonAgreement& r) {
  nlohmann::ordered_json j;
  j["accepts"] = r.accepted;
  j["objects"] = r.objects;
  j["agreement"] = r.agreement;
  j["ci95"] = {r.ci95.lo, r.ci95.hi};
  j["chance"] = r.chance;
  j["found"] = r.found;
  return j;
}

// OUT/reasons.{md,json,csv}.
void write_reasons(const EvalRunResult& result) {
  const eval::ReasonReport& report = result.reason_report;
  nlohmann::ordered_json j;
  j["method"] = result.reasons_method;
  j["contributions_of"] = result.reason_names;
  j["drives"] = report.drives;
  nlohmann::ordered_json rules;
  for (const auto& r : report.per_rule) rules[r.rule] = reason_row_json(r);
  j["per_rule"] = rules;
  j["overall"] = reason_row_json(report.overall);
  j["best_constant"] = report.best_constant;
  nlohmann::ordered_json important;
  for (const auto& [reason, n] : report.important_reasons) important[reason.empty() ? "none" : reason] = n;
  j["scored_important"] = important;
  atomic_write(result.out_dir + "/reasons.json", j.dump(2) + "\n");
  atomic_write(result.out_dir + "/reasons.md", eval::reasons_markdown(report, result.reasons_method));
  const auto number = [](double v) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.6g", v);
    return std::string(buf);
  };
  std::string csv = "drive,frame,obj_id,label,score,rule,reason,raw_score,bias";
  const std::string prefix = result.reasons_method == "guidance_ablation" ? ",drop_" : ",cue_";
  for (const auto& c : result.reason_names) csv += prefix + c;
  csv += "\n";
  for (size_t i = 0; i < result.objects.size(); ++i) {
    const auto& o = result.objects[i];
    const auto& a = result.attributions[i];
    csv += o.drive_id + "," + std::to_string(o.frame) + "," + std::to_string(o.obj_id) + "," + std::to_string(o.label) +
           "," + number(o.score) + "," + (result.rules.empty() ? "" : result.rules[i]) + "," + result.reasons[i] + "," +
           number(1.0 / (1.0 + std::exp(-a.total()))) + "," + number(a.bias);
    for (double c : a.cues) csv += "," + number(c);
    csv += "\n";
  }
  atomic_write(result.out_dir + "/reasons.csv", csv);
}

// OUT/reliability.png: the scores given and, when the run is calibrated, the model's own.
void write_reliability(const ExperimentConfig& config, const EvalRequest& request, const EvalRunResult& result) {
  const eval::CalibrationReport& c = result.calibration;
  std::vector<ReliabilitySeries> series;
  if (c.method != "none") series.push_back({"model's own scores", c.bins_uncalibrated, c.ece_uncalibrated});
  series.push_back({c.method == "none" ? "model's own scores" : c.method + " calibration", c.bins, c.ece});
  write_reliability_png(result.out_dir + "/reliability.png", series,
                        "Reliability, " + config.name + " (" + request.split + "), " +
                            std::to_string(result.evaluation.overall.objects) + " objects");
}

void write_eval_outputs(const ExperimentConfig& config, const EvalRequest& request,
                        EvalRunResult& result) {
  result.out_dir = !request.out_dir.empty() ? request.out_dir
                   : request.split == "test" ? request.run_dir + "/eval"
                                             : request.run_dir + "/eval-" + request.split;
  make_dirs(result.out_dir);
  atomic_write(result.out_dir + "/scores.csv", eval::scores_csv(result.objects));
  atomic_write(result.out_dir + "/metrics.json",
               evaluation_json(result.evaluation, request.split, &result.calibration) + "\n");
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
    write_reliability(config, request, result);
  }
  info.calibration = eval::calibration_markdown(result.calibration, config.eval.pr_curve ? "reliability.png" : "");
  atomic_write(result.out_dir + "/report.md", eval::markdown_report(result.evaluation, info));
  if (!result.reasons_method.empty()) write_reasons(result);
}

// ECE and reliability bins of the scores given and of the model's own (before the calibration).
eval::CalibrationReport calibration_of(const std::string& method, const std::vector<eval::ScoredObject>& objects,
                                       const std::vector<eval::ScoredObject>& uncalibrated) {
  return eval::calibration_report(method, eval::scores_of(objects),
                                  method == "none" ? std::vector<double>{} : eval::scores_of(uncalibrated),
                                  eval::labels_of(objects));
}

}  // namespace

eval::Evaluation evaluate_objects(const std::vector<eval::ScoredObject>& objects,
                                  const eval::EvalConfig& config) {
  eval::Evaluation e = eval::evaluate(objects, config.threshold);
  if (config.bootstrap > 0) {
    eval::BootstrapOptions options;
    options.resamples = config.bootstrap;
    options.seed = static_cast<uint64_t>(config.bootstrap_seed);
    e.ap_ci95 = eval::bootstrap_ap_ci(objects, options);
    std::vector<double> drive_aps;
    for (const auto& [id, m] : e.per_drive) drive_aps.push_back(m.ap);
    e.mean_drive_ap_ci95 = eval::bootstrap_mean_ci(drive_aps, options);
  }
  return e;
}

EvalRunResult evaluate_run(const ExperimentConfig& config, const EvalRequest& request) {
  if (request.split != "train" && request.split != "test" && request.split != "all")
    throw Error("eval: --split must be train, test or all, got '" + request.split + "'");
  at::set_num_threads(config.train.threads);
  EvalData d = eval_data(config, request);
  EvalRunResult result;
  result.drives = drive_ids(d.clips);
  const auto start = std::chrono::steady_clock::now();
  run::RunScoringOptions scoring;
  scoring.cache = d.cache.get();
  scoring.progress = request.progress;
  scoring.label = "eval " + request.split;
  const auto calibration = run::open_calibration(config, request.run_dir);  // once, before scoring
  const auto uncalibrated = run::score_run_clips_uncalibrated(config, request.run_dir, d.drives, pointers(d.clips), scoring);
  result.objects = uncalibrated;
  run::calibrate_scores(result.objects, calibration);
  result.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  result.clips = static_cast<int64_t>(d.clips.size());
  result.evaluation = evaluate_objects(result.objects, config.eval);
  result.calibration = calibration_of(config.eval.calibration, result.objects, uncalibrated);
  result.rules = object_rules(result.objects, request.sources.annotations_dir);
  if (!result.rules.empty())
    result.evaluation.per_rule =
        eval::evaluate_per_rule(result.objects, result.rules, config.eval, data::rule_label_names());
  if (request.write_outputs && config.eval.reasons) explain_objects(config, request, d, result);
  if (request.write_outputs) write_eval_outputs(config, request, result);
  return result;
}

}  // namespace toi::train
