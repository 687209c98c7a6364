#include "train/ablate.h"

#include <nlohmann/json.hpp>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <limits>

#include <opencv2/core.hpp>

#include "core/error.h"
#include "core/fs.h"
#include "core/text.h"
#include "eval/paper_tables.h"
#include "eval/report.h"
#include "model/importance_net.h"
#include "prep/saliency.h"
#include "train/baseline_run.h"
#include "run/run_scoring.h"
#include "train/evaluate_run.h"
#include "eval/seed_table.h"
#include "train/trainer.h"

namespace toi::train {
namespace {

using eval::kNaN;

// Our Table 2 rows (configs/ablation/table2_row<K>.yaml) and the paper's row each stands for
// (an index into eval::paper_table2(); -1: the paper has no such row).
struct Table2Row {
  const char* label;
  int paper_row;
};
const std::vector<Table2Row>& table2_rows() {
  static const std::vector<Table2Row> rows = {
      {"YOLO-style box prior", 0},       {"Ohn-Bar (attributes + visual)", 1},
      {"Goal", 2},                       {"Zhang", 3},
      {"Li", 4},                         {"saliency: spectral residual", -1},
      {"saliency: fine-grained", -1},    {"Ours (importance_net)", 8},
  };
  return rows;
}

size_t row_count(int table) {
  return table == 2 ? table2_rows().size() : eval::paper_ablation_table(table).rows.size();
}

std::string row_label(int table, size_t k) {
  return table == 2 ? table2_rows()[k].label : eval::paper_ablation_table(table).rows[k].label;
}

// The row file's keys over `base` (empty: the row file with its own inherit:), then overrides.
ExperimentConfig row_config(const std::string& base, const std::string& row_file,
                            const std::vector<std::string>& overrides) {
  ExperimentConfig config;
  if (base.empty()) {
    config = load_config(row_file);
  } else {
    config = load_config(base);
    apply_yaml(config, read_file(row_file), row_file);  // the row's own keys (inherit ignored)
  }
  for (const auto& o : overrides) apply_override(config, o);
  return config;
}

// Seeds of a row: the training-free / deterministic kinds run once.
int seeds_of(const ExperimentConfig& config, int seeds) {
  const std::string& k = config.model.kind;
  return k == "saliency" || k == "heuristic" || k == "logreg" || k == "ohnbar" ? 1 : seeds;
}

// The config a run trains, without its name: two rows of different tables that train the same
// network (Table 4 #1 = Table 3 #2, ...) give the same text.
std::string training_identity(ExperimentConfig config) {
  config.name.clear();
  return to_yaml(config);
}

// A run folder of OUT (OUT/table*_row*/ or its seed*/) other than run_dir whose config.yaml
// trains the same network: its training is shared rather than repeated. Empty when none.
std::string twin_run(const std::string& out_dir, const ExperimentConfig& config, const std::string& run_dir) {
  namespace fs = std::filesystem;
  std::vector<fs::path> candidates;
  for (const auto& row : fs::directory_iterator(out_dir)) {
    if (!row.is_directory() || row.path().filename().string().rfind("table", 0) != 0) continue;
    candidates.push_back(row.path());
    for (const auto& seed : fs::directory_iterator(row.path()))
      if (seed.is_directory() && seed.path().filename().string().rfind("seed", 0) == 0) candidates.push_back(seed.path());
  }
  std::sort(candidates.begin(), candidates.end());
  const std::string identity = training_identity(config);
  const fs::path self = fs::weakly_canonical(run_dir);
  for (const auto& dir : candidates) {
    if (fs::weakly_canonical(dir) == self || !file_exists((dir / "config.yaml").string())) continue;
    if (training_identity(load_config((dir / "config.yaml").string())) == identity) return dir.string();
  }
  return "";
}

// The first seed's metrics with AP, F1 and accuracy replaced by their means over the seeds.
eval::Metrics seed_mean(const std::vector<eval::Metrics>& seeds) {
  eval::Metrics m = seeds.front();
  m.ap = m.f1 = m.accuracy = 0;
  for (const auto& s : seeds) {
    m.ap += s.ap / static_cast<double>(seeds.size());
    m.f1 += s.f1 / static_cast<double>(seeds.size());
    m.accuracy += s.accuracy / static_cast<double>(seeds.size());
  }
  return m;
}

// The run folder a row's seed trains in: its own, unless it has none yet and another run of OUT
// trains the same network; then that twin's (with the twin's config, the same network under
// the twin's name), and run_dir keeps only same_as.txt naming it.
std::string shared_or_own_run(const std::string& out_dir, ExperimentConfig& config, const std::string& run_dir) {
  if (file_exists(run_dir + "/config.yaml")) return run_dir;
  const std::string twin = twin_run(out_dir, config, run_dir);
  if (twin.empty()) return run_dir;
  spdlog::info("ablate: {} trains the same network as {}: shared", run_dir, twin);
  make_dirs(run_dir);
  atomic_write(run_dir + "/same_as.txt", twin + "\n");
  config = load_config(twin + "/config.yaml");
  return twin;
}

EvalRunResult train_and_score(const ExperimentConfig& config, const AblateRequest& request,
                              const std::string& run_dir) {
  TrainRequest train;
  train.sources = request.sources;
  train.run_dir = run_dir;
  train.resume = run::has_trained_state(run_dir);
  TrainHooks hooks;
  hooks.progress = request.progress;
  const TrainResult trained = run_training(config, train, hooks);
  if (trained.interrupted)
    throw Error(run_dir, 0,
                "ablation interrupted by signal " + std::to_string(trained.signal) +
                    "; run the same command again to continue");
  EvalRequest eval;
  eval.run_dir = run_dir;
  eval.sources = request.sources;
  eval.split = "test";
  eval.progress = request.progress;
  return evaluate_run(config, eval);
}

// Below the paper's layout: every row's seed-mean AP with its drive-and-seed CI, its paired
// difference to row 1, and the AP per rule group on synthetic sets (eval/seed_table.h); there
// also each rule group's paired difference between the last row (the full model in Tables 2-6)
// and every other row, so removing a module shows in its rule's group.
std::string rule_difference_section(const std::vector<eval::SeededRow>& rows,
                                    const std::vector<std::vector<eval::RuleDifference>>& diffs, size_t full) {
  const std::string table = eval::rule_difference_table(rows, diffs, full);
  if (table.empty()) return "";
  return "\n\nEach rule group (its important objects against every unimportant one): AP of the full model " +
         rows[full].label + " minus the row's, seed-mean, with the paired 95 % CI (drives and seed indices drawn "
         "once for both rows). An interval above 0: the row's missing module costs that rule beyond the noise.\n\n" +
         table;
}

std::string seed_statistics(const std::vector<eval::SeededRow>& rows, const ExperimentConfig& config,
                            const std::string& out_dir, const std::string& table, bool full_model_last) {
  if (config.eval.bootstrap <= 0) return "";
  eval::BootstrapOptions options;
  options.resamples = config.eval.bootstrap;
  options.seed = static_cast<uint64_t>(config.eval.bootstrap_seed);
  const auto stats = eval::seeded_row_stats(rows, options);
  const size_t full = full_model_last && !rows.empty() ? rows.size() - 1 : rows.size();
  const auto rule_diffs = eval::rule_differences(rows, options, full);
  nlohmann::ordered_json j = nlohmann::ordered_json::array();
  for (size_t k = 0; k < rows.size(); ++k) {
    const auto& st = stats[k];
    nlohmann::ordered_json row{{"row", rows[k].label}, {"seeds", rows[k].seeds.size()}, {"ap_mean", st.ap_mean},
                               {"ap_std", st.ap_std}, {"ap_ci95", {st.ap_ci95.lo, st.ap_ci95.hi}},
                               {"ap_minus_row1", st.diff_mean}, {"ap_minus_row1_ci95", {st.diff_ci95.lo, st.diff_ci95.hi}}};
    for (const auto& [rule, ap] : st.rule_ap) row["rule_ap"][rule] = ap;
    for (const auto& d : rule_diffs[k])
      row["rule_ap_full_minus_row"][d.rule] = {{"mean", d.mean}, {"ci95", {d.ci95.lo, d.ci95.hi}}};
    j.push_back(row);
  }
  atomic_write(out_dir + "/" + table + "_seeds.json", j.dump(2) + "\n");
  return "\n\nEvery row over its seeds on the same test drives: mean ± std of the AP, its 95 % CI by a "
         "bootstrap over drives and seeds (" + std::to_string(options.resamples) + " resamples), the paired "
         "difference to row 1 (the first row run, with --rows) with its CI (drives and seed indices drawn once for both rows), and on synthetic "
         "sets the seed-mean AP of each rule group (eval/per_rule.h).\n\n" +
         eval::seeded_table(rows, stats) + rule_difference_section(rows, rule_diffs, full);
}

double median_of(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v.empty() ? kNaN : v[v.size() / 2];
}

// Forward time of one clip of `objects` objects at the config's sizes (random weights and
// inputs; warm-up, then the median of `repetitions`), as `toi bench`'s ms/clip. The saliency
// rows: one map of an original-size (1242 x 375) frame and the means inside the boxes.
double forward_ms_per_clip(const ExperimentConfig& config, int objects, int repetitions) {
  using clock = std::chrono::steady_clock;
  std::vector<double> ms;
  if (config.model.kind == "saliency") {
    cv::Mat frame(375, 1242, CV_8UC3);
    cv::randu(frame, 0, 255);
    std::vector<data::Box> boxes(static_cast<size_t>(objects), data::Box{100, 100, 200, 250});
    for (int r = 0; r <= repetitions; ++r) {
      const auto t0 = clock::now();
      prep::mean_in_boxes(prep::saliency_map(frame, config.model.saliency_method), boxes);
      if (r > 0) ms.push_back(std::chrono::duration<double, std::milli>(clock::now() - t0).count());
    }
    return median_of(ms);
  }
  if (run::is_clip_scored(config.model)) return kNaN;  // not timed: no one network
  const model::ModelConfig& c = config.model;
  const int64_t t = config.data.clip_length, n = objects, s = c.input_size;
  model::ImportanceNet net(c);
  net->eval();
  torch::NoGradGuard no_grad;
  model::ClipBatch batch;
  batch.frames = torch::rand({1, t, 3, s, s});
  batch.flows = torch::rand({1, t, 3, s, s});
  batch.semantic = torch::rand({1, 3, s, s});
  torch::Tensor lo = torch::rand({1, n, 1, 2}).expand({1, n, t, 2}) * (0.7 * s);
  batch.boxes = torch::cat({lo, lo + torch::rand({1, n, 1, 2}).expand({1, n, t, 2}) * (0.25 * s) + 8.0}, 3).contiguous();
  batch.valid = torch::ones({1, n}, torch::kBool);
  batch.lanes = torch::rand({1, c.lanes, c.lane_points, 2});
  batch.lane_valid = torch::ones({1, c.lanes}, torch::kBool);
  batch.yaw_rate = torch::tensor({1.0f});
  batch.speed = torch::tensor({8.0f});
  batch.future_yaw_rate = torch::ones({1, c.future_frames});
  batch.future_speed = torch::full({1, c.future_frames}, 8.0f);
  if (c.box_features > 0) batch.box_features = torch::rand({1, n, c.box_features});
  for (int r = 0; r <= repetitions; ++r) {
    const auto t0 = clock::now();
    net->forward(batch);
    if (r > 0) ms.push_back(std::chrono::duration<double, std::milli>(clock::now() - t0).count());
  }
  return median_of(ms);
}

struct MeanStd {
  double mean = kNaN, std = kNaN;
};
MeanStd mean_std(const std::vector<double>& v) {
  MeanStd m;
  if (v.empty()) return m;
  double sum = 0;
  for (double x : v) sum += x;
  m.mean = sum / v.size();
  if (v.size() < 2) return m;
  double ss = 0;
  for (double x : v) ss += (x - m.mean) * (x - m.mean);
  m.std = std::sqrt(ss / (v.size() - 1));
  return m;
}

std::string format_fixed(double v, int digits) {
  char buffer[48];
  std::snprintf(buffer, sizeof buffer, "%.*f", digits, v);
  return buffer;
}

std::string pct(double v) { return std::isnan(v) ? "-" : format_fixed(100.0 * v, 1); }
std::string paper_figure(double v) { return std::isnan(v) ? "-" : format_fixed(v, 0); }
std::string with_std(const MeanStd& m) {
  if (std::isnan(m.mean)) return "-";
  return pct(m.mean) + (std::isnan(m.std) ? "" : " ± " + pct(m.std));
}

// Table 2 in the paper's layout: each of our rows under the paper's row it stands for (the
// paper's SOD rows, which have no counterpart here, as paper-only lines).
std::string format_table2(const std::vector<AblationRow>& rows, size_t seeds) {
  const auto& paper = eval::paper_table2();
  std::vector<std::vector<std::string>> cells = {
      {"Method", "paper TOI AP", "F1", "Acc", "paper Ohn-Bar AP", "F1", "Acc", "paper ms/clip", "our AP",
       "our F1", "our Acc", "seeds", "objects", "our ms/clip"}};
  auto paper_cells = [&](std::vector<std::string>& c, int p) {
    for (double v : {paper[p].toi_ap, paper[p].toi_f1, paper[p].toi_acc, paper[p].ohnbar_ap, paper[p].ohnbar_f1,
                     paper[p].ohnbar_acc, paper[p].ms_per_clip})
      c.push_back(paper_figure(v));
  };
  auto our_cells = [&](std::vector<std::string>& c, const AblationRow& r) {
    std::vector<double> ap, f1, acc;
    for (const auto& m : r.seeds) {
      ap.push_back(m.ap);
      f1.push_back(m.f1);
      acc.push_back(m.accuracy);
    }
    c.push_back(with_std(mean_std(ap)));
    c.push_back(with_std(mean_std(f1)));
    c.push_back(with_std(mean_std(acc)));
    c.push_back(std::to_string(r.seeds.size()));
    c.push_back(r.seeds.empty() ? "-" : std::to_string(r.seeds[0].objects));
    c.push_back(std::isnan(r.ms_per_clip) ? "-" : format_fixed(r.ms_per_clip, 1));
  };
  const auto& ours = table2_rows();
  for (size_t k = 0; k < ours.size(); ++k) {
    if (ours[k].paper_row == 8) {  // the paper's SOD rows come before Ours
      for (int p = 5; p <= 7; ++p) {
        std::vector<std::string> c = {paper[p].method + " (paper only)"};
        paper_cells(c, p);
        for (int i = 0; i < 6; ++i) c.push_back("-");
        cells.push_back(c);
      }
    }
    std::vector<std::string> c = {ours[k].label};
    if (ours[k].paper_row >= 0) {
      paper_cells(c, ours[k].paper_row);
    } else {
      for (int i = 0; i < 7; ++i) c.push_back(i == 6 ? "(SOD rows)" : "-");
    }
    for (const auto& r : rows)
      if (r.index == k) our_cells(c, r);
    cells.push_back(c);
  }
  return "Table 2: comparison with baselines (figures in %; ours: mean ± std over " + std::to_string(seeds) +
         " training seed(s), deterministic rows once)\n\n" + eval::aligned_table(cells);
}

std::string table2_json(const std::vector<AblationRow>& rows) {
  nlohmann::ordered_json j = nlohmann::ordered_json::array();
  for (size_t k = 0; k < rows.size(); ++k) {
    nlohmann::ordered_json r;
    r["row"] = rows[k].index + 1;
    r["method"] = table2_rows()[rows[k].index].label;
    r["config"] = rows[k].config_file;
    for (const char* key : {"ap", "f1", "accuracy"}) r[key] = nlohmann::ordered_json::array();
    for (const auto& m : rows[k].seeds) {
      r["ap"].push_back(m.ap);
      r["f1"].push_back(m.f1);
      r["accuracy"].push_back(m.accuracy);
      r["objects"] = m.objects;
    }
    r["ms_per_clip"] = std::isnan(rows[k].ms_per_clip) ? nlohmann::ordered_json() : nlohmann::ordered_json(rows[k].ms_per_clip);
    j.push_back(r);
  }
  return j.dump(2) + "\n";
}

}  // namespace

std::vector<std::string> ablation_row_files(int table, const std::string& ablation_dir, const std::vector<int>& only) {
  const size_t rows = row_count(table);
  for (int k : only)
    if (k < 1 || static_cast<size_t>(k) > rows)
      throw Error("ablate: --rows " + std::to_string(k) + ": Table " + std::to_string(table) + " has rows 1-" +
                  std::to_string(rows));
  std::vector<std::string> files;
  for (size_t k = 1; k <= rows; ++k) {
    const bool wanted = only.empty() || std::find(only.begin(), only.end(), static_cast<int>(k)) != only.end();
    const std::string path = ablation_dir + "/table" + std::to_string(table) + "_row" +
                             std::to_string(k) + ".yaml";
    if (wanted && !file_exists(path))
      throw Error(path, 0,
                  "missing: Table " + std::to_string(table) + " has " +
                      std::to_string(rows) + " rows, each a config file table" +
                      std::to_string(table) + "_row<K>.yaml in " + ablation_dir);
    files.push_back(wanted ? path : "");
  }
  return files;
}

AblateResult run_ablation(const AblateRequest& request) {
  if (request.out_dir.empty()) throw Error("ablate: an output folder (--out) is required");
  if (request.seeds < 1) throw Error("ablate: --seeds must be >= 1");
  const auto files = ablation_row_files(request.table, request.ablation_dir, request.rows);
  make_dirs(request.out_dir);
  AblateResult result;
  std::vector<eval::SeededRow> seeded_rows;
  const std::string table = "table" + std::to_string(request.table);
  for (size_t k = 0; k < files.size(); ++k) {
    if (files[k].empty()) continue;  // not among --rows
    ExperimentConfig config = row_config(request.base_config, files[k], request.overrides);
    // One folder of frozen maps for all rows (keyed by the backbones' weights).
    if (config.train.feature_cache_dir.empty()) config.train.feature_cache_dir = request.out_dir + "/backbone_maps";
    const std::string row_dir = request.out_dir + "/" + table + "_row" + std::to_string(k + 1);
    const int seeds = seeds_of(config, request.seeds);
    AblationRow row{k, files[k], row_dir, {}, {}, kNaN};
    eval::SeededRow& seeded_row = seeded_rows.emplace_back();
    seeded_row.label = "#" + std::to_string(k + 1);
    for (int s = 0; s < seeds; ++s) {
      ExperimentConfig seeded = config;
      seeded.train.seed = config.train.seed + s;
      const std::string run_dir =
          shared_or_own_run(request.out_dir, seeded, request.seeds > 1 ? row_dir + "/seed" + std::to_string(s) : row_dir);
      spdlog::info("ablate: Table {} row {} ({}), seed {}: {} -> {}", request.table, k + 1,
                   row_label(request.table, k), seeded.train.seed, files[k], run_dir);
      EvalRunResult scored = train_and_score(seeded, request, run_dir);
      row.seeds.push_back(scored.evaluation.overall);
      seeded_row.seeds.push_back(std::move(scored.objects));
      seeded_row.per_rule.push_back(std::move(scored.evaluation.per_rule));
      if (!scored.rules.empty()) seeded_row.rules.push_back(std::move(scored.rules));
    }
    row.test = seed_mean(row.seeds);  // tables 3-7: the mean over seeds of AP, F1 and accuracy
    if (request.table == 2) {
      const ExperimentConfig speed = request.speed_config.empty()
                                         ? config
                                         : row_config(request.speed_config, files[k], request.speed_overrides);
      row.ms_per_clip = forward_ms_per_clip(speed, request.speed_objects, request.speed_repetitions);
    }
    result.rows.push_back(row);
  }
  if (request.table == 2) {
    result.table = format_table2(result.rows, static_cast<size_t>(request.seeds));
    atomic_write(request.out_dir + "/table2.json", table2_json(result.rows));
  } else {
    std::vector<std::optional<eval::Metrics>> ours(files.size());
    for (const auto& r : result.rows) ours[r.index] = r.test;
    result.table = eval::format_ablation_table(eval::paper_ablation_table(request.table), ours);
  }
  result.table += seed_statistics(seeded_rows, row_config(request.base_config, result.rows[0].config_file, request.overrides),
                                  request.out_dir, table, request.table != 7);
  atomic_write(request.out_dir + "/" + table + ".md", result.table);
  return result;
}

}  // namespace toi::train
