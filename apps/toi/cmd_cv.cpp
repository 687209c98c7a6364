// `toi cv`: by-drive K-fold cross-validation with several training seeds and a drive-bootstrap CI.
#include <iostream>

#include "common.h"
#include "train/cross_validation.h"

namespace toi::app {

void add_cv_command(CLI::App& app) {
  auto* cmd = app.add_subcommand(
      "cv",
      "By-drive K-fold cross-validation: every drive tested once per training seed; folds "
      "balanced by important objects (OUT/folds.txt); each fold an ordinary, resumable run "
      "folder OUT/seed<S>/fold<K>; prints and writes OUT/cv.md and OUT/cv.json (per fold, "
      "pooled, mean +- std, drive-bootstrap 95 % CI of the pooled AP)");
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
  cmd->add_flag("--json", *json, "print OUT/cv.json instead of OUT/cv.md");
  cmd->add_flag("--quiet", *quiet, "no progress bars");
  cmd->callback([opts, data, request, json, quiet] {
    ExperimentConfig config = opts->resolve();
    data->apply(config);
    request->sources.annotations_dir = data->annotations_dir;
    request->sources.raw_dir = data->raw_dir;
    request->config_label = opts->config_file.empty() ? config.name : opts->config_file;
    request->hooks.progress = !*quiet && !*json;
    add_fault_injection(request->hooks);
    const auto result = train::run_cross_validation(config, *request);
    std::cout << (*json ? result.json : result.markdown);
  });
}

}  // namespace toi::app
