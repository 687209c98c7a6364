#pragma once
// Shared CLI plumbing: the options every command has (--config, --set, data flags) and the
// resolved config written beside every output.
#include <CLI/CLI.hpp>

#include <string>
#include <vector>

#include "config/experiment.h"
#include "train/trainer.h"

namespace toi::app {

// --config FILE and --set section.key=value (repeatable), common to every command.
struct ConfigOptions {
  std::string config_file;
  std::vector<std::string> overrides;
  void add_to(CLI::App& cmd);
  ExperimentConfig resolve() const;  // defaults <- file <- overrides; throws toi::Error
};

// --raw DIR, --annotations DIR, --format toi|ohnbar: the data flags of every command.
struct DataOptions {
  std::string raw_dir;
  std::string annotations_dir;
  std::string format;  // empty: the config's data.format
  void add_to(CLI::App& cmd, bool require_annotations = true);
  void apply(ExperimentConfig& config) const;  // --format overrides data.format
};

// Fault injection for tests (TOI_FAULT_SIGNAL_AFTER_STEP=N:KILL|TERM|INT): the process sends
// itself the signal right after optimiser step N (of each training it runs); TOI_FAULT_RANK=R
// restricts it to data-parallel rank R.
void add_fault_injection(train::TrainHooks& hooks);

// Writes the resolved config as DIR/config.yaml (atomically).
void write_resolved_config(const ExperimentConfig& config, const std::string& dir);

// Each command lives in its own file: cmd_<name>.cpp.
void add_config_command(CLI::App& app);
void add_dataset_command(CLI::App& app);
void add_synth_command(CLI::App& app);
void add_predict_command(CLI::App& app);
void add_bench_command(CLI::App& app);
void add_prepare_command(CLI::App& app);
void add_model_info_command(CLI::App& app);
void add_train_command(CLI::App& app);
void add_eval_command(CLI::App& app);
void add_calibrate_command(CLI::App& app);
void add_ablate_command(CLI::App& app);
void add_cv_command(CLI::App& app);
void add_detect_command(CLI::App& app);
void add_track_command(CLI::App& app);
void add_track_eval_command(CLI::App& app);

}  // namespace toi::app
