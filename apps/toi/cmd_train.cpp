// `toi train`: trains a model on clips of TOI-format (or Ohn-Bar) annotations, resumably.
#include <iostream>

#include "common.h"
#include "core/error.h"
#include "train/evaluate_run.h"
#include "train/trainer.h"

namespace toi::app {

void add_train_command(CLI::App& app) {
  auto* cmd = app.add_subcommand(
      "train",
      "Train the importance model: SGD + cosine schedule, BCE + focal loss, per-epoch test "
      "metrics (RUN/metrics.jsonl), atomic checkpoints (each epoch, every "
      "train.checkpoint_every steps, on SIGINT/SIGTERM); --resume continues exactly");
  auto opts = std::make_shared<ConfigOptions>();
  auto data = std::make_shared<DataOptions>();
  auto cache = std::make_shared<std::string>();
  auto out = std::make_shared<std::string>();
  auto resume = std::make_shared<bool>(false);
  auto quiet = std::make_shared<bool>(false);
  opts->add_to(*cmd);
  data->add_to(*cmd);
  cmd->add_option("--cache", *cache, "prepared inputs made by `toi prepare` (needed unless image-free)")
      ->check(CLI::ExistingDirectory);
  cmd->add_option("--out", *out, "run folder (config.yaml, split.txt, checkpoint.pt, metrics.jsonl)")
      ->required();
  cmd->add_flag("--resume", *resume,
                "continue the run in --out from its checkpoint (config: the run's config.yaml "
                "unless --config is given; it must be the same)");
  cmd->add_flag("--quiet", *quiet, "no progress bars");
  cmd->callback([opts, data, cache, out, resume, quiet] {
    ExperimentConfig config = (*resume && opts->config_file.empty())
                                  ? train::run_config(*out, opts->overrides)
                                  : opts->resolve();
    data->apply(config);
    train::TrainRequest request;
    request.sources = {data->annotations_dir, data->raw_dir, *cache};
    request.run_dir = *out;
    request.resume = *resume;
    train::TrainHooks hooks;
    hooks.progress = !*quiet;
    add_fault_injection(hooks);
    const auto result = train::run_training(config, request, hooks);
    if (result.interrupted) {
      std::cerr << "interrupted by signal " << result.signal << " after " << result.steps
                << " steps; checkpoint " << result.checkpoint << "\n"
                << "continue with: toi train --out " << *out << " --resume --annotations ...\n";
      throw CLI::RuntimeError(128 + result.signal);
    }
    std::cout << "trained " << result.history.size() << " epochs (" << result.steps
              << " steps): " << result.checkpoint << "\n";
    if (!result.history.empty() && result.history.back().evaluated) {
      const auto& m = result.history.back().test;
      std::cout << "test: AP " << eval::format_percent(m.ap) << "  F1 "
                << eval::format_percent(m.f1) << "  Acc " << eval::format_percent(m.accuracy)
                << "  (" << m.objects << " objects)\n";
    }
  });
}

}  // namespace toi::app
