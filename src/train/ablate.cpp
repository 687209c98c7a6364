#include "train/ablate.h"

#include <spdlog/spdlog.h>

#include "core/error.h"
#include "core/fs.h"
#include "core/text.h"
#include "eval/paper_tables.h"
#include "train/evaluate_run.h"
#include "train/trainer.h"

namespace toi::train {

std::vector<std::string> ablation_row_files(int table, const std::string& ablation_dir) {
  const auto& paper = eval::paper_ablation_table(table);
  std::vector<std::string> files;
  for (size_t k = 1; k <= paper.rows.size(); ++k) {
    const std::string path = ablation_dir + "/table" + std::to_string(table) + "_row" +
                             std::to_string(k) + ".yaml";
    if (!file_exists(path))
      throw Error(path, 0,
                  "missing: Table " + std::to_string(table) + " has " +
                      std::to_string(paper.rows.size()) + " rows, each a config file table" +
                      std::to_string(table) + "_row<K>.yaml in " + ablation_dir);
    files.push_back(path);
  }
  return files;
}

AblateResult run_ablation(const AblateRequest& request) {
  if (request.out_dir.empty()) throw Error("ablate: an output folder (--out) is required");
  const auto& paper = eval::paper_ablation_table(request.table);
  const auto files = ablation_row_files(request.table, request.ablation_dir);
  make_dirs(request.out_dir);
  AblateResult result;
  std::vector<std::optional<eval::Metrics>> ours;
  for (size_t k = 0; k < files.size(); ++k) {
    ExperimentConfig config;
    if (request.base_config.empty()) {
      config = load_config(files[k]);
    } else {
      config = load_config(request.base_config);
      apply_yaml(config, read_file(files[k]), files[k]);  // the row's own keys (inherit ignored)
    }
    for (const auto& o : request.overrides) apply_override(config, o);
    const std::string name = "table" + std::to_string(request.table) + "_row" + std::to_string(k + 1);
    const std::string run_dir = request.out_dir + "/" + name;
    spdlog::info("ablate: Table {} row {} ({}): {} -> {}", request.table, k + 1,
                 paper.rows[k].label, files[k], run_dir);

    TrainRequest train;
    train.sources = request.sources;
    train.run_dir = run_dir;
    train.resume = has_trained_state(run_dir);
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
    const EvalRunResult scored = evaluate_run(config, eval);
    result.rows.push_back({files[k], run_dir, scored.evaluation.overall});
    ours.emplace_back(scored.evaluation.overall);
  }
  result.table = eval::format_ablation_table(paper, ours);
  atomic_write(request.out_dir + "/table" + std::to_string(request.table) + ".md",
               result.table);
  return result;
}

}  // namespace toi::train
