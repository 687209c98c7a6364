// toi: on-road object importance estimation (NeurIPS 2024, multi-fold top-down guidance).
#include <CLI/CLI.hpp>
#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>

#include <iostream>

#include "common.h"
#include "core/error.h"
#include "core/process.h"

int main(int argc, char** argv) {
  // Log lines go to stderr, so that what a command prints (tables, --json) is stdout alone.
  spdlog::set_default_logger(spdlog::stderr_color_mt("toi"));
  toi::keep_freed_memory();  // core/process.h: MB-sized activations without page faults
  CLI::App app{
      "toi: on-road object importance estimation with multi-fold top-down guidance\n"
      "(driver intention, semantic context, traffic rules). Run `toi <command> --help`."};
  app.require_subcommand(1);
  app.set_version_flag("--version", "toi 0.1.0");
  toi::app::add_config_command(app);
  toi::app::add_dataset_command(app);
  toi::app::add_synth_command(app);
  toi::app::add_prepare_command(app);
  toi::app::add_predict_command(app);
  toi::app::add_bench_command(app);
  toi::app::add_model_info_command(app);
  toi::app::add_train_command(app);
  toi::app::add_eval_command(app);
  toi::app::add_calibrate_command(app);
  toi::app::add_ablate_command(app);
  toi::app::add_cv_command(app);
  toi::app::add_detect_command(app);
  toi::app::add_track_command(app);
  toi::app::add_track_eval_command(app);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  } catch (const toi::Error& e) {
    std::cerr << "error: " << e.what() << "\n";
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "error: " << e.what() << "\n";
    return 3;
  }
  return 0;
}
