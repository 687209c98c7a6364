// `toi ablate`: trains and evaluates the rows of one of the paper's ablation tables.
#include <iostream>

#include "common.h"
#include "train/ablate.h"

namespace toi::app {

void add_ablate_command(CLI::App& app) {
  auto* cmd = app.add_subcommand(
      "ablate",
      "Train and evaluate every row of the paper's Table 2-7 (configs/ablation/"
      "table<N>_row<K>.yaml) and print the table with our numbers beside the paper's; below it each "
      "row's seed mean, CI and paired difference to row 1, and on synthetic sets each rule group's paired "
      "difference to the full model (last row). A row whose network another run in --out already trains "
      "is scored from that run (ROW/same_as.txt); an interrupted ablation resumes");
  auto request = std::make_shared<train::AblateRequest>();
  auto data = std::make_shared<DataOptions>();
  auto quiet = std::make_shared<bool>(false);
  cmd->add_option("--table", request->table, "paper table: 2 (baselines), 3, 4, 5, 6 or 7")
      ->required()
      ->check(CLI::Range(2, 7));
  cmd->add_option("--rows", request->rows,
                  "only these rows (1-based, repeatable; default: every row); the others stay blank in the table")
      ->check(CLI::PositiveNumber);
  cmd->add_option("--seeds", request->seeds,
                  "K > 1: train every row with K seeds (train.seed + 0..K-1) into ROW/seed<S>/; mean (± std)")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  cmd->add_option("--speed-config", request->speed_config,
                  "Table 2: time each row's forward pass at this config's sizes (the row's keys over it), "
                  "e.g. configs/paper.yaml; default: the row's training config")
      ->check(CLI::ExistingFile);
  cmd->add_option("--speed-set", request->speed_overrides, "override for the timed configs (repeatable)")
      ->type_name("KEY=VALUE");
  cmd->add_option("--speed-objects", request->speed_objects, "N of the timed clip")->check(CLI::PositiveNumber)
      ->capture_default_str();
  cmd->add_option("--ablation-dir", request->ablation_dir, "folder of the row configs")
      ->check(CLI::ExistingDirectory)
      ->capture_default_str();
  cmd->add_option("--base-config", request->base_config,
                  "apply each row file's own keys over this config instead of its inherit:")
      ->check(CLI::ExistingFile);
  cmd->add_option("--set", request->overrides,
                  "override applied on top of every row, e.g. model.input_size=64 (repeatable)")
      ->type_name("KEY=VALUE");
  data->add_to(*cmd);
  cmd->add_option("--cache", request->sources.cache_dir, "prepared inputs made by `toi prepare`")
      ->check(CLI::ExistingDirectory);
  cmd->add_option("--out", request->out_dir, "folder of the rows' run folders and table<N>.md")
      ->required();
  cmd->add_flag("--quiet", *quiet, "no progress bars");
  cmd->callback([request, data, quiet] {
    if (!data->format.empty()) request->overrides.push_back("data.format=" + data->format);
    request->sources.annotations_dir = data->annotations_dir;
    request->sources.raw_dir = data->raw_dir;
    request->progress = !*quiet;
    const auto result = train::run_ablation(*request);
    std::cout << result.table;
  });
}

}  // namespace toi::app
