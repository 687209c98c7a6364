// `toi train`: trains a model on clips of TOI-format (or Ohn-Bar) annotations, resumably.
#include <spdlog/spdlog.h>

#include <chrono>
#include <iostream>

#include "common.h"
#include "core/error.h"
#include "train/distributed.h"
#include "train/evaluate_run.h"
#include "train/trainer.h"

namespace toi::app {
namespace {

// This command line without `--nproc N` / `--nproc=N`: what each local rank runs.
std::vector<std::string> rank_command_line() {
  std::vector<std::string> args = train::own_command_line(), out;
  for (size_t i = 0; i < args.size(); ++i) {
    if (args[i] == "--nproc") {
      ++i;
      continue;
    }
    if (args[i].rfind("--nproc=", 0) == 0) continue;
    out.push_back(args[i]);
  }
  return out;
}

}  // namespace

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
  auto nproc = std::make_shared<int>(1);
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
  cmd->add_option("--nproc", *nproc,
                  "data-parallel ranks on this machine: runs N copies of this command (each with "
                  "train.threads threads) that all-reduce gradients over loopback (Gloo); "
                  "train.batch_size stays the global batch. Across machines, start one `toi train` "
                  "per rank with torchrun's WORLD_SIZE, RANK, MASTER_ADDR, MASTER_PORT instead "
                  "(docs/training.md)")
      ->check(CLI::Range(1, 256));
  cmd->callback([opts, data, cache, out, resume, quiet, nproc] {
    ExperimentConfig config = (*resume && opts->config_file.empty())
                                  ? train::run_config(*out, opts->overrides)
                                  : opts->resolve();
    data->apply(config);
    if (*nproc > 1) {
      train::check_data_parallel(config, *nproc);  // once, before any rank starts
      const int code = train::launch_local_ranks(*nproc, rank_command_line(), std::chrono::seconds(15));
      if (code != 0) throw CLI::RuntimeError(code);
      return;
    }
    train::TrainRequest request;
    request.sources = {data->annotations_dir, data->raw_dir, *cache};
    request.run_dir = *out;
    request.resume = *resume;
    request.world = train::world_from_environment();
    const bool lead = request.world.rank == 0;
    if (!lead) spdlog::set_level(spdlog::level::warn);  // rank 0 reports for all
    train::TrainHooks hooks;
    hooks.progress = !*quiet && lead;
    add_fault_injection(hooks);
    const auto result = train::run_training(config, request, hooks);
    if (!lead) {
      if (result.interrupted) throw CLI::RuntimeError(128 + result.signal);
      return;
    }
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
      const bool frame_split = config.data.split == "frames" && config.data.split_file.empty();
      std::cout << "test (" << (frame_split ? "frame split" : "held-out drives") << "): AP "
                << eval::format_percent(m.ap) << "  F1 " << eval::format_percent(m.f1) << "  Acc "
                << eval::format_percent(m.accuracy) << "  (" << m.objects << " objects)\n";
      if (frame_split)
        spdlog::warn("train: data.split=frames (the paper's random frame split): the test frames sit between "
                     "training frames of the same drives, so this figure does not measure how the model does on "
                     "a drive it never saw; for that, data.split=drives or `toi cv` (docs/training.md)");
    }
  });
}

}  // namespace toi::app
