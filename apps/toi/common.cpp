#include "common.h"

#include <csignal>
#include <cstdlib>

#include "core/error.h"
#include "core/fs.h"
#include "model/machine.h"

#include <spdlog/spdlog.h>

namespace toi::app {

// Fault injection for tests (TOI_FAULT_SIGNAL_AFTER_STEP=N:KILL|TERM|INT): the process sends
// itself the signal right after optimiser step N, as a crash or an operator would. With
// TOI_FAULT_RANK=R only data-parallel rank R (environment RANK) does.
void add_fault_injection(train::TrainHooks& hooks) {
  const char* spec = std::getenv("TOI_FAULT_SIGNAL_AFTER_STEP");
  if (!spec || !*spec) return;
  const char* only_rank = std::getenv("TOI_FAULT_RANK");
  const char* rank = std::getenv("RANK");
  if (only_rank && *only_rank && std::string(only_rank) != (rank && *rank ? rank : "0")) return;
  const std::string s(spec);
  const auto colon = s.find(':');
  const long step = std::strtol(s.substr(0, colon).c_str(), nullptr, 10);
  const std::string name = colon == std::string::npos ? "KILL" : s.substr(colon + 1);
  const int signal = name == "TERM" ? SIGTERM : name == "INT" ? SIGINT : SIGKILL;
  if (step <= 0) throw Error("TOI_FAULT_SIGNAL_AFTER_STEP: expected STEP[:KILL|TERM|INT], got '" + s + "'");
  hooks.after_step = [step, signal](int64_t global_step, model::ImportanceNet&) {
    if (global_step == step) std::raise(signal);
  };
}

void ConfigOptions::add_to(CLI::App& cmd) {
  cmd.add_option("--config", config_file, "experiment config YAML (default: built-in defaults)")
      ->check(CLI::ExistingFile);
  cmd.add_option("--set", overrides, "override a config value: section.key=value (repeatable)")
      ->type_name("KEY=VALUE");
}

ExperimentConfig ConfigOptions::resolve() const {
  ExperimentConfig config = config_file.empty() ? ExperimentConfig{} : load_config(config_file);
  for (const auto& o : overrides) apply_override(config, o);
  const bool bf16 = config.model.precision == "bf16" || config.infer.heads_precision == "bf16";
  if (bf16 && !model::cpu_has_bf16_kernels())
    spdlog::warn("bf16 requested (model.precision={}, infer.heads_precision={}) on a CPU without AVX-512 ({}), or with "
                 "oneDNN capped below it (ONEDNN_MAX_CPU_ISA={}): "
                 "LibTorch 1.13 has no fast bf16 kernels here and falls back to reference code tens of times "
                 "slower than fp32; use fp32 (configs/paper.yaml) on this machine",
                 config.model.precision, config.infer.heads_precision, model::cpu_description(),
                 model::onednn_isa_cap().empty() ? "unset" : model::onednn_isa_cap());
  return config;
}

void DataOptions::add_to(CLI::App& cmd, bool require_annotations) {
  auto* ann = cmd.add_option("--annotations", annotations_dir,
                             "annotation folder (TOI: one XXXX.txt per drive; Ohn-Bar: S1..S18)")
                  ->check(CLI::ExistingDirectory);
  if (require_annotations) ann->required();
  cmd.add_option("--raw", raw_dir, "KITTI raw root (holds 2011_09_26/2011_09_26_drive_XXXX_sync)")
      ->check(CLI::ExistingDirectory);
  cmd.add_option("--format", format, "annotation format (default: data.format of the config)")
      ->check(CLI::IsMember({"toi", "ohnbar"}));
}

void DataOptions::apply(ExperimentConfig& config) const {
  if (!format.empty()) config.data.format = format;
}

void write_resolved_config(const ExperimentConfig& config, const std::string& dir) {
  atomic_write(dir + "/config.yaml", to_yaml(config));
}

}  // namespace toi::app
