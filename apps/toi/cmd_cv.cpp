// `toi cv`: by-drive K-fold cross-validation with several training seeds and a drive-bootstrap CI.
#include <iostream>

#include "common.h"
#include "core/error.h"
#include "train/cross_validation.h"

namespace toi::app {

void add_cv_command(CLI::App& app) {
  auto* cmd = app.add_subcommand(
      "cv",
      "By-drive K-fold cross-validation: every drive tested once per training seed; folds "
      "balanced by important objects (OUT/folds.txt); each fold an ordinary, resumable run "
      "folder OUT/seed<S>/fold<K>; prints and writes OUT/cv.md and OUT/cv.json (per fold, "
      "pooled, mean +- std, drive-bootstrap 95 % CI of the pooled AP). With --select: nested CV, "
      "each outer fold's model chosen among the candidates by an inner by-drive CV over its "
      "training drives only (OUT/inner/...), so the pooled figure is that of the choice itself");
  auto opts = std::make_shared<ConfigOptions>();
  auto data = std::make_shared<DataOptions>();
  auto request = std::make_shared<train::CvRequest>();
  auto json = std::make_shared<bool>(false);
  auto quiet = std::make_shared<bool>(false);
  opts->add_to(*cmd);
  data->add_to(*cmd);
  cmd->add_option("--cache", request->sources.cache_dir,
                  "prepared inputs made by `toi prepare` (needed unless image-free)")
      ->check(CLI::ExistingDirectory);
  cmd->add_option("--folds", request->folds, "K: folds over the drives (data.split_seed seeds "
                                             "the assignment)")
      ->capture_default_str();
  cmd->add_option("--seeds", request->seeds,
                  "S: training seeds per fold (train.seed, train.seed + 1, ...)")
      ->capture_default_str();
  cmd->add_option("--out", request->out_dir, "output folder (resumable: run the same command "
                                             "again to continue)")
      ->required();
  cmd->add_option("--paired-with", request->paired_with,
                  "another finished `toi cv` output over the same drives: report the paired "
                  "drive-bootstrap CI of the difference of the pooled APs")
      ->check(CLI::ExistingDirectory);
  auto select = std::make_shared<std::vector<std::string>>();
  cmd->add_option("--select", *select,
                  "nested CV among these candidates: FILE or FILE:section.key=value,... (each "
                  "gets --set first, then its own values); --config is then not needed")
      ->expected(1, -1);
  cmd->add_option("--inner-folds", request->inner_folds,
                  "inner folds of --select (0: --folds - 1, capped by the training drives with an "
                  "important object)")
      ->capture_default_str();
  cmd->add_flag("--json", *json, "print OUT/cv.json instead of OUT/cv.md");
  cmd->add_flag("--quiet", *quiet, "no progress bars");
  cmd->callback([opts, data, request, json, quiet, select] {
    for (const auto& spec : *select) {
      request->candidates.push_back(train::parse_candidate(spec, opts->overrides));
      data->apply(request->candidates.back().config);
    }
    if (!opts->config_file.empty() && !select->empty())
      throw Error("cv: give either --config (one config) or --select (candidates), not both");
    ExperimentConfig config = select->empty() ? opts->resolve() : request->candidates.front().config;
    data->apply(config);
    request->sources.annotations_dir = data->annotations_dir;
    request->sources.raw_dir = data->raw_dir;
    request->config_label = !select->empty()         ? "select " + std::to_string(select->size()) + " candidates"
                            : opts->config_file.empty() ? config.name
                                                        : opts->config_file;
    request->hooks.progress = !*quiet && !*json;
    add_fault_injection(request->hooks);
    const auto result = train::run_cross_validation(config, *request);
    std::cout << (*json ? result.json : result.markdown);
  });
}

}  // namespace toi::app
