// `toi bench`: end-to-end inference benchmark, from-scratch clips vs streaming.
#include <iostream>

#include "common.h"
#include "core/error.h"
#include "core/fs.h"
#include "infer/bench.h"

namespace toi::app {

void add_bench_command(CLI::App& app) {
  auto* cmd = app.add_subcommand(
      "bench",
      "End-to-end inference benchmark on synthetic original-size frames (random weights): the model on a\n"
      "whole clip from scratch vs the streaming estimator (one new frame), for N objects per frame.\n"
      "Paper-size model by default (configs select others). Prints a table, or JSON with --json.");
  auto opts = std::make_shared<ConfigOptions>();
  auto bench = std::make_shared<infer::BenchOptions>();
  auto json = std::make_shared<bool>(false);
  auto out = std::make_shared<std::string>();
  auto quiet = std::make_shared<bool>(false);
  opts->add_to(*cmd);
  cmd->add_flag("--json", *json, "print JSON: {\"results\": [{objects, clip_ms, stream_ms_per_frame, ...}], ...}");
  cmd->add_option("--frames", bench->frames, "streaming frames measured per N (after the ring buffer fills)")
      ->capture_default_str();
  cmd->add_option("--objects", bench->objects, "objects per frame (N), repeatable")->capture_default_str();
  cmd->add_option("--warmup", bench->warmup, "warm-up pushes / clip forwards")->capture_default_str();
  cmd->add_option("--repetitions", bench->clip_repetitions, "measured clip forwards per N")->capture_default_str();
  bench->precisions = {"all"};
  cmd->add_option("--precision", bench->precisions,
                  "fp32 | bf16 | int8 | all (those this CPU runs) | config (model.precision and infer.heads_precision); "
                  "repeatable, run side by side on the same weights")
      ->capture_default_str();
  cmd->add_option("--out", *out, "also write the JSON to this file");
  cmd->add_flag("--quiet", *quiet, "no progress bars");
  cmd->callback([opts, bench, json, out, quiet] {
    const ExperimentConfig config = opts->resolve();
    infer::BenchOptions options = *bench;
    if (options.precisions == std::vector<std::string>{"config"}) options.precisions.clear();
    const auto report = infer::run_bench(config, options, !*quiet);
    const std::string text = infer::bench_json(report);
    if (!out->empty()) atomic_write(*out, text);
    std::cout << (*json ? text : infer::bench_table(report));
  });
}

}  // namespace toi::app
