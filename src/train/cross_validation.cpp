#include "train/cross_validation.h"

#include <nlohmann/json.hpp>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <cmath>
#include <numeric>
#include <sstream>

#include "core/error.h"
#include "core/fs.h"
#include "core/text.h"
#include "data/dataset.h"
#include "data/split.h"
#include "eval/bootstrap.h"
#include "run/run_folder.h"
#include "train/evaluate_run.h"
#include "train/pr_plot.h"
#include "train/trainer.h"

namespace toi::train {
namespace {

std::string join(const std::vector<std::string>& parts, const std::string& sep) {
  std::string out;
  for (size_t i = 0; i < parts.size(); ++i) out += (i ? sep : "") + parts[i];
  return out;
}

struct DriveCount {
  std::string id;
  int64_t positives = 0, objects = 0;
};

std::vector<DriveCount> count_drives(const std::vector<data::Drive>& drives) {
  std::vector<DriveCount> out;
  for (const auto& d : drives) {
    DriveCount c{d.id, 0, static_cast<int64_t>(d.rows.size())};
    for (const auto& r : d.rows) c.positives += r.label;
    out.push_back(c);
  }
  return out;
}

std::string folds_text(const std::vector<std::vector<std::string>>& folds,
                       const std::vector<DriveCount>& counts) {
  std::string out = "# toi cv folds: fold drive positives objects\n";
  for (size_t k = 0; k < folds.size(); ++k)
    for (const auto& id : folds[k])
      for (const auto& c : counts)
        if (c.id == id)
          out += std::to_string(k + 1) + " " + id + " " + std::to_string(c.positives) + " " +
                 std::to_string(c.objects) + "\n";
  return out;
}

// The fold's config: a by-drive split testing `test_drives`, training seed `seed`.
ExperimentConfig fold_config(ExperimentConfig config, const std::vector<std::string>& test_drives,
                             int seed) {
  config.data.split = "drives";
  config.data.test_drives = test_drives;
  config.data.split_file.clear();
  config.train.seed = seed;
  return config;
}

// Trains (or resumes) one fold's run and returns its test objects as RUN/eval/scores.csv has
// them (so a restarted cross-validation, which reads finished folds back, gives the same
// numbers as an uninterrupted one).
std::vector<eval::ScoredObject> run_fold(const ExperimentConfig& config, const CvRequest& request,
                                         const std::string& run_dir) {
  const std::string scores = run_dir + "/eval/scores.csv";
  if (run::has_trained_state(run_dir) && file_exists(scores) &&
      file_exists(run_dir + "/eval/metrics.json") &&
      read_file(run_dir + "/config.yaml") == to_yaml(config))
    return eval::parse_scores_csv(read_file(scores), scores);
  TrainRequest train;
  train.sources = request.sources;
  train.run_dir = run_dir;
  train.resume = run::has_trained_state(run_dir);
  const TrainResult trained = run_training(config, train, request.hooks);
  if (trained.interrupted)
    throw Error(run_dir, 0, "cross-validation interrupted by signal " +
                                std::to_string(trained.signal) +
                                "; run the same command again to continue");
  EvalRequest eval;
  eval.run_dir = run_dir;
  eval.sources = request.sources;
  eval.split = "test";
  eval.progress = request.hooks.progress;
  evaluate_run(config, eval);
  return eval::parse_scores_csv(read_file(scores), scores);
}

double mean_of(const std::vector<double>& v) {
  return v.empty() ? std::nan("") : std::accumulate(v.begin(), v.end(), 0.0) / v.size();
}

double sample_std(const std::vector<double>& v) {
  if (v.size() < 2) return std::nan("");
  const double m = mean_of(v);
  double ss = 0;
  for (double x : v) ss += (x - m) * (x - m);
  return std::sqrt(ss / static_cast<double>(v.size() - 1));
}

nlohmann::ordered_json metrics_json(const eval::Metrics& m) {
  nlohmann::ordered_json j;
  j["ap"] = m.ap;
  j["f1"] = m.f1;
  j["acc"] = m.accuracy;
  j["objects"] = m.objects;
  j["positives"] = m.positives;
  return j;
}

std::string cv_json(const CvResult& r, const CvRequest& request, const ExperimentConfig& config) {
  nlohmann::ordered_json j;
  j["config"] = request.config_label.empty() ? config.name : request.config_label;
  j["name"] = config.name;
  j["model_kind"] = config.model.kind;
  j["k"] = r.folds.size();
  j["seeds"] = request.seeds;
  j["drives"] = r.pooled.per_drive.size();
  nlohmann::ordered_json pooled = metrics_json(r.pooled.overall);
  pooled["ap_ci95"] = {r.pooled.ap_ci95.lo, r.pooled.ap_ci95.hi};
  pooled["mean_drive_ap"] = r.pooled.mean_drive_ap;
  pooled["mean_drive_ap_ci95"] = {r.pooled.mean_drive_ap_ci95.lo, r.pooled.mean_drive_ap_ci95.hi};
  pooled["ap_drives"] = r.pooled.ap_drives;
  j["pooled"] = pooled;
  j["bootstrap_resamples"] = r.resamples;
  j["mean_ap"] = r.mean_ap;
  j["std_ap"] = r.std_ap;
  nlohmann::ordered_json seeds = nlohmann::ordered_json::array();
  for (size_t s = 0; s < r.per_seed.size(); ++s) {
    auto m = metrics_json(r.per_seed[s]);
    m["seed"] = config.train.seed + static_cast<int>(s);
    seeds.push_back(m);
  }
  j["per_seed"] = seeds;
  nlohmann::ordered_json folds = nlohmann::ordered_json::array();
  for (const auto& f : r.runs) {
    nlohmann::ordered_json fj;
    fj["seed"] = f.seed;
    fj["fold"] = f.fold;
    fj["drives"] = f.test_drives;
    const nlohmann::ordered_json m = metrics_json(f.test);
    for (const auto& item : m.items()) fj[item.key()] = item.value();
    fj["run"] = f.run_dir;
    if (f.chosen >= 0) {
      fj["chosen"] = request.candidates[static_cast<size_t>(f.chosen)].label;
      nlohmann::ordered_json inner;
      for (size_t i = 0; i < f.inner_ap.size(); ++i) inner[request.candidates[i].label] = f.inner_ap[i];
      fj["inner_ap"] = inner;
    }
    folds.push_back(fj);
  }
  j["folds"] = folds;
  if (!request.candidates.empty()) {
    nlohmann::ordered_json select;
    nlohmann::ordered_json labels = nlohmann::ordered_json::array(), picks;
    for (size_t i = 0; i < request.candidates.size(); ++i) {
      labels.push_back(request.candidates[i].label);
      picks[request.candidates[i].label] = std::count_if(
          r.runs.begin(), r.runs.end(), [&](const CvFold& f) { return f.chosen == static_cast<int>(i); });
    }
    select["candidates"] = labels;
    select["picks"] = picks;
    j["select"] = select;
  }
  if (!r.calibration.empty()) {
    nlohmann::ordered_json rows = nlohmann::ordered_json::array();
    for (const auto& c : r.calibration) rows.push_back({{"method", c.method}, {"ece", c.ece}, {"ap", c.ap}});
    j["calibration_out_of_fold"] = rows;
  }
  nlohmann::ordered_json per_drive;
  for (const auto& [id, m] : r.pooled.per_drive) per_drive[id] = metrics_json(m);
  j["per_drive"] = per_drive;
  if (r.paired) {
    nlohmann::ordered_json pj;
    pj["with"] = r.paired->other;
    pj["ap"] = r.paired->ap;
    pj["other_ap"] = r.paired->other_ap;
    pj["ap_difference"] = r.paired->ap - r.paired->other_ap;
    pj["ap_difference_ci95"] = {r.paired->difference_ci.lo, r.paired->difference_ci.hi};
    j["paired"] = pj;
  }
  return j.dump(2) + "\n";
}

// Nested CV: the candidates, and per outer fold the inner AP of each and the pick.
std::string selection_markdown(const CvResult& r, const CvRequest& request) {
  std::ostringstream md;
  md << "## Selection (nested: each outer fold's model chosen by an inner by-drive CV over its training drives)\n\n";
  for (size_t i = 0; i < request.candidates.size(); ++i)
    md << "- c" << i << ": `" << request.candidates[i].label << "`\n";
  std::vector<std::string> head{"seed", "fold", "chosen"};
  for (size_t i = 0; i < request.candidates.size(); ++i) head.push_back("inner AP c" + std::to_string(i));
  std::vector<std::vector<std::string>> rows{head};
  for (const auto& f : r.runs) {
    std::vector<std::string> row{std::to_string(f.seed), std::to_string(f.fold), "c" + std::to_string(f.chosen)};
    for (double ap : f.inner_ap) row.push_back(eval::format_percent(ap));
    rows.push_back(row);
  }
  md << "\n" << eval::aligned_table(rows) << "\n";
  return md.str();
}

std::string cv_markdown(const CvResult& r, const CvRequest& request, const ExperimentConfig& config) {
  std::ostringstream md;
  const auto& p = r.pooled.overall;
  md << "# Cross-validation of `" << (request.config_label.empty() ? config.name : request.config_label)
     << "` (model.kind " << config.model.kind << ")\n\n"
     << "- " << r.folds.size() << "-fold by drive over " << r.pooled.per_drive.size()
     << " drives, " << request.seeds << " training seed(s); folds in `folds.txt`\n"
     << "- pooled over every test object of every seed (" << p.objects << " objects, "
     << p.positives << " important): **AP " << eval::format_percent(p.ap) << "**, 95 % CI "
     << eval::format_interval(r.pooled.ap_ci95) << " (percentile bootstrap resampling drives, "
     << r.resamples << " resamples); F1 " << eval::format_percent(p.f1) << ", Acc "
     << eval::format_percent(p.accuracy) << "\n"
     << "- " << eval::mean_drive_ap_text(r.pooled) << " (each drive's AP pooled over the seeds)\n"
     << "- fold AP mean " << eval::format_percent(r.mean_ap) << " +- "
     << eval::format_percent(r.std_ap) << " (sample std over " << r.runs.size()
     << " fold runs)\n\n";
  std::vector<std::vector<std::string>> rows{{"seed", "fold", "drives", "objects", "important",
                                              "AP", "F1", "Acc"}};
  for (const auto& f : r.runs)
    rows.push_back({std::to_string(f.seed), std::to_string(f.fold), join(f.test_drives, " "),
                    std::to_string(f.test.objects), std::to_string(f.test.positives),
                    eval::format_percent(f.test.ap), eval::format_percent(f.test.f1),
                    eval::format_percent(f.test.accuracy)});
  for (size_t s = 0; s < r.per_seed.size(); ++s)
    rows.push_back({std::to_string(config.train.seed + static_cast<int>(s)), "pooled", "all",
                    std::to_string(r.per_seed[s].objects), std::to_string(r.per_seed[s].positives),
                    eval::format_percent(r.per_seed[s].ap), eval::format_percent(r.per_seed[s].f1),
                    eval::format_percent(r.per_seed[s].accuracy)});
  if (r.paired)
    md << "- paired with `" << r.paired->other << "` (pooled AP " << eval::format_percent(r.paired->other_ap)
       << "): AP difference " << eval::format_percent(r.paired->ap - r.paired->other_ap)
       << ", 95 % CI " << eval::format_interval(r.paired->difference_ci)
       << " (the same drives resampled on both sides)\n\n";
  if (!request.candidates.empty()) md << selection_markdown(r, request);
  if (!r.calibration.empty()) md << cv_calibration_markdown(r.calibration, "reliability.png");
  md << "## Folds\n\n" << eval::aligned_table(rows) << "\n## Per drive (pooled over seeds)\n\n"
     << eval::metrics_table(r.pooled) << "\n";
  return md.str();
}

// Runs done against runs planned, with the time to go.
struct Progress {
  size_t done = 0, total = 0;
  std::chrono::steady_clock::time_point start = std::chrono::steady_clock::now();
  void step(const std::string& what) {
    ++done;
    const double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    spdlog::info("cv: {}/{} runs done ({}); {:.0f} s elapsed, about {:.0f} s to go", done, total, what, elapsed,
                 elapsed / static_cast<double>(done) * static_cast<double>(total - done));
  }
};

std::vector<data::Drive> drives_among(const std::vector<data::Drive>& drives, const std::vector<std::string>& ids) {
  std::vector<data::Drive> out;
  for (const auto& d : drives)
    if (std::find(ids.begin(), ids.end(), d.id) != ids.end()) out.push_back(d);
  return out;
}

// Inner folds over `train`: --inner-folds, or folds - 1 capped by the drives with an important
// object (a fold without one has no AP).
int inner_fold_count(const CvRequest& request, const std::vector<data::Drive>& train) {
  if (request.inner_folds > 0) return request.inner_folds;
  const auto counts = count_drives(train);
  const int with_positive = static_cast<int>(
      std::count_if(counts.begin(), counts.end(), [](const DriveCount& c) { return c.positives > 0; }));
  return std::max(2, std::min(request.folds - 1, with_positive));
}

// The outer training drives of fold k: every drive of the other folds.
std::vector<std::string> outer_training(const std::vector<std::vector<std::string>>& folds, size_t k) {
  std::vector<std::string> ids;
  for (size_t f = 0; f < folds.size(); ++f)
    if (f != k) ids.insert(ids.end(), folds[f].begin(), folds[f].end());
  std::sort(ids.begin(), ids.end());
  return ids;
}

// Nested CV: the inner CV of every candidate over the outer fold's training drives; returns the
// index of the best pooled inner AP (ties: the earlier candidate) and fills fold.inner_ap.
int select_candidate(const CvRequest& request, const std::vector<data::Drive>& drives,
                     const std::vector<std::string>& train_ids, CvFold& fold, Progress& progress) {
  const auto train = drives_among(drives, train_ids);
  const auto& first = request.candidates.front().config;
  const auto inner = make_folds(train, inner_fold_count(request, train), first.data.split_seed);
  const std::string base = request.out_dir + "/inner/seed" + std::to_string(fold.seed) + "/fold" +
                           std::to_string(fold.fold);
  int best = 0;
  std::vector<std::vector<eval::ScoredObject>> oof(request.candidates.size());
  for (size_t i = 0; i < request.candidates.size(); ++i) {
    std::vector<eval::ScoredObject>& objects = oof[i];
    for (size_t j = 0; j < inner.size(); ++j) {
      ExperimentConfig c = fold_config(request.candidates[i].config, inner[j], fold.seed);
      c.data.drives = train_ids;
      c.eval.calibration = "none";  // the choice is by AP, which a run's calibration keeps
      const auto part = run_fold(c, request, base + "/c" + std::to_string(i) + "/fold" + std::to_string(j + 1));
      objects.insert(objects.end(), part.begin(), part.end());
      progress.step("inner, candidate " + std::to_string(i));
    }
    fold.inner_ap.push_back(eval::evaluate(objects, first.eval.threshold).overall.ap);
    const double ap = fold.inner_ap.back(), top = fold.inner_ap[static_cast<size_t>(best)];
    if (std::isfinite(ap) && (!std::isfinite(top) || ap > top)) best = static_cast<int>(i);
  }
  fold.scores.inner = std::move(oof[static_cast<size_t>(best)]);
  spdlog::info("cv: seed {} fold {}: inner CV over {} drives ({} folds) picks candidate {} ({}), inner AP {}",
               fold.seed, fold.fold, train_ids.size(), inner.size(), best, request.candidates[best].label,
               eval::format_percent(fold.inner_ap[static_cast<size_t>(best)]));
  return best;
}

// Nested CV of candidates that do not calibrate themselves: the out-of-fold calibration rows and
// OUT/reliability.png (none next to platt and isotonic).
void write_calibration(const CvRequest& request, CvResult& result) {
  const bool calibrated = std::any_of(request.candidates.begin(), request.candidates.end(),
                                      [](const CvCandidate& c) { return c.config.eval.calibration != "none"; });
  if (request.candidates.empty() || calibrated) return;
  std::vector<FoldScores> folds;
  for (const auto& f : result.runs) folds.push_back(f.scores);
  result.calibration = cv_calibration(folds);
  std::vector<ReliabilitySeries> series;
  for (const auto& row : result.calibration) series.push_back({row.method, row.bins, row.ece});
  write_reliability_png(request.out_dir + "/reliability.png", series, "out-of-fold calibration of the nested CV");
}

void validate(const CvRequest& request) {
  if (request.out_dir.empty()) throw Error("cv: an output folder (--out) is required");
  if (request.seeds < 1) throw Error("cv: --seeds must be at least 1");
}

// Writes OUT/folds.txt, or checks that an existing one (an earlier, interrupted run) agrees.
void write_folds(const std::string& path, const std::string& text) {
  if (file_exists(path) && read_file(path) != text)
    throw Error(path, 0,
                "the output folder holds folds of another assignment (other drives, --folds or "
                "data.split_seed); choose another --out");
  if (!file_exists(path)) atomic_write(path, text);
}

CvPaired paired_with(const std::vector<eval::ScoredObject>& ours, const std::string& other,
                     const eval::EvalConfig& config) {
  const auto theirs = read_cv_scores(other);
  CvPaired p;
  p.other = other;
  p.ap = eval::evaluate(ours, config.threshold).overall.ap;
  p.other_ap = eval::evaluate(theirs, config.threshold).overall.ap;
  eval::BootstrapOptions options;
  options.resamples = std::max(1, config.bootstrap);
  options.seed = static_cast<uint64_t>(config.bootstrap_seed);
  p.difference_ci = eval::bootstrap_ap_difference_ci(ours, theirs, options);
  return p;
}

}  // namespace

std::vector<eval::ScoredObject> read_cv_scores(const std::string& out_dir) {
  std::vector<std::string> files;
  if (std::filesystem::is_directory(out_dir))
    for (const auto& seed : std::filesystem::directory_iterator(out_dir))
      if (seed.is_directory() && seed.path().filename().string().rfind("seed", 0) == 0)
        for (const auto& fold : std::filesystem::directory_iterator(seed.path()))
          if (file_exists(fold.path().string() + "/eval/scores.csv"))
            files.push_back(fold.path().string() + "/eval/scores.csv");
  if (files.empty())
    throw Error(out_dir, 0, "expected the output folder of a finished `toi cv` (seed*/fold*/eval/scores.csv)");
  std::sort(files.begin(), files.end());
  std::vector<eval::ScoredObject> out;
  for (const auto& f : files) {
    auto part = eval::parse_scores_csv(read_file(f), f);
    out.insert(out.end(), part.begin(), part.end());
  }
  return out;
}

CvCandidate parse_candidate(const std::string& spec, const std::vector<std::string>& overrides) {
  const size_t colon = spec.find(':');
  CvCandidate c;
  c.label = spec;
  const std::string file = spec.substr(0, colon);
  if (file.empty()) throw Error("cv --select '" + spec + "': expected FILE or FILE:section.key=value,...");
  c.config = load_config(file);
  for (const auto& o : overrides) apply_override(c.config, o);
  if (colon != std::string::npos)
    for (size_t at = colon + 1; at <= spec.size();) {
      const size_t end = std::min(spec.find(',', at), spec.size());
      if (end > at) apply_override(c.config, spec.substr(at, end - at));
      at = end + 1;
    }
  return c;
}

std::vector<std::vector<std::string>> make_folds(const std::vector<data::Drive>& drives, int k,
                                                 int seed) {
  auto counts = count_drives(drives);
  const auto with_positive = std::count_if(counts.begin(), counts.end(),
                                           [](const DriveCount& c) { return c.positives > 0; });
  if (k < 2) throw Error("cv: --folds must be at least 2, got " + std::to_string(k));
  if (k > with_positive)
    throw Error("cv: --folds " + std::to_string(k) + " is more than the " +
                std::to_string(with_positive) + " drives with an important object (of " +
                std::to_string(counts.size()) + " drives); a fold without one has no AP");
  uint64_t prng = static_cast<uint64_t>(static_cast<int64_t>(seed)) ^ 0x63762d666f6c6473ULL;
  for (size_t i = counts.size(); i > 1; --i)
    std::swap(counts[i - 1], counts[data::splitmix64_next(prng) % i]);
  std::stable_sort(counts.begin(), counts.end(), [](const DriveCount& a, const DriveCount& b) {
    return a.positives > b.positives;
  });
  std::vector<std::vector<std::string>> folds(static_cast<size_t>(k));
  std::vector<int64_t> positives(folds.size(), 0), objects(folds.size(), 0);
  for (const auto& c : counts) {
    size_t best = 0;
    for (size_t f = 1; f < folds.size(); ++f)
      if (std::make_pair(positives[f], objects[f]) < std::make_pair(positives[best], objects[best]))
        best = f;
    folds[best].push_back(c.id);
    positives[best] += c.positives;
    objects[best] += c.objects;
  }
  for (auto& f : folds) std::sort(f.begin(), f.end());
  return folds;
}

namespace {

// Runs planned: one per outer fold and seed, plus each candidate's inner folds when nested.
size_t planned_runs(const CvRequest& request, size_t folds) {
  const int inner = request.inner_folds > 0 ? request.inner_folds : std::max(2, request.folds - 1);  // at most
  const size_t per_outer = 1 + request.candidates.size() * static_cast<size_t>(inner);
  return folds * static_cast<size_t>(request.seeds) * (request.candidates.empty() ? 1 : per_outer);
}

// Outer fold k of training seed `seed`: the config (or, nested, the candidate the inner CV
// picks) trained on the other folds and scored on fold k; its test objects go to `objects`.
CvFold run_outer_fold(const ExperimentConfig& config, const CvRequest& request, const std::vector<data::Drive>& drives,
                      const std::vector<std::vector<std::string>>& folds, size_t k, int seed, Progress& progress,
                      std::vector<eval::ScoredObject>& objects) {
  CvFold fold;
  fold.seed = seed;
  fold.fold = static_cast<int>(k + 1);
  fold.test_drives = folds[k];
  fold.run_dir = request.out_dir + "/seed" + std::to_string(fold.seed) + "/fold" + std::to_string(fold.fold);
  if (!request.candidates.empty())
    fold.chosen = select_candidate(request, drives, outer_training(folds, k), fold, progress);
  const ExperimentConfig& chosen = fold.chosen < 0 ? config : request.candidates[static_cast<size_t>(fold.chosen)].config;
  spdlog::info("cv: seed {} fold {}/{} (drives {}) -> {}", fold.seed, fold.fold, folds.size(),
               join(fold.test_drives, " "), fold.run_dir);
  const auto scored = run_fold(fold_config(chosen, fold.test_drives, fold.seed), request, fold.run_dir);
  fold.test = eval::evaluate(scored, config.eval.threshold).overall;
  fold.scores.test = scored;
  objects.insert(objects.end(), scored.begin(), scored.end());
  progress.step("outer, fold AP " + eval::format_percent(fold.test.ap));
  return fold;
}

}  // namespace

CvResult run_cross_validation(const ExperimentConfig& config, const CvRequest& request) {
  validate(request);
  const auto drives =
      data::load_drives(request.sources.annotations_dir, request.sources.raw_dir, config.data);
  CvResult result;
  result.folds = make_folds(drives, request.folds, config.data.split_seed);
  make_dirs(request.out_dir);
  write_folds(request.out_dir + "/folds.txt", folds_text(result.folds, count_drives(drives)));

  std::vector<eval::ScoredObject> all;
  std::vector<double> fold_aps;
  Progress progress;
  progress.total = planned_runs(request, result.folds.size());
  for (int s = 0; s < request.seeds; ++s) {
    std::vector<eval::ScoredObject> seed_objects;
    for (size_t k = 0; k < result.folds.size(); ++k) {
      result.runs.push_back(
          run_outer_fold(config, request, drives, result.folds, k, config.train.seed + s, progress, seed_objects));
      fold_aps.push_back(result.runs.back().test.ap);
    }
    result.per_seed.push_back(eval::evaluate(seed_objects, config.eval.threshold).overall);
    all.insert(all.end(), seed_objects.begin(), seed_objects.end());
  }
  result.pooled = evaluate_objects(all, config.eval);
  result.resamples = config.eval.bootstrap;
  result.mean_ap = mean_of(fold_aps);
  result.std_ap = sample_std(fold_aps);
  if (!request.paired_with.empty()) result.paired = paired_with(all, request.paired_with, config.eval);
  write_calibration(request, result);
  result.markdown = cv_markdown(result, request, config);
  result.json = cv_json(result, request, config);
  atomic_write(request.out_dir + "/cv.md", result.markdown);
  atomic_write(request.out_dir + "/cv.json", result.json);
  return result;
}

}  // namespace toi::train
