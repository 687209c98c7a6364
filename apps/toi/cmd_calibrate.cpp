// `toi calibrate`: int8 activation ranges of a trained run's backbones (RUN/int8_calibration.json).
#include <cstdio>

#include "common.h"
#include "train/calibrate.h"
#include "train/evaluate_run.h"

namespace toi::app {

void add_calibrate_command(CLI::App& app) {
  auto* cmd = app.add_subcommand(
      "calibrate",
      "Measure the activation ranges of a trained run's backbones over frames of its training split and "
      "write RUN/int8_calibration.json: then `toi predict --precision auto` (or int8) and "
      "`toi eval --set model.precision=int8` run the backbones in int8 (docs/inference.md)");
  auto request = std::make_shared<train::CalibrateRequest>();
  auto data = std::make_shared<DataOptions>();
  auto overrides = std::make_shared<std::vector<std::string>>();
  cmd->add_option("--run", request->run_dir, "run folder made by `toi train`")->required()->check(CLI::ExistingDirectory);
  data->add_to(*cmd);
  cmd->add_option("--cache", request->sources.cache_dir, "prepared inputs made by `toi prepare` (the images)")
      ->required()
      ->check(CLI::ExistingDirectory);
  cmd->add_option("--frames", request->frames, "training frames to calibrate on (evenly spaced clip ends)")
      ->capture_default_str();
  cmd->add_option("--check", request->check,
                  "then score this split of the run with fp32 and with int8 backbones: AP of both, the paired "
                  "drive-bootstrap 95 % CI of the difference, the per-object score deviation (JSON)")
      ->check(CLI::IsMember({"test", "train", "all"}));
  cmd->add_option("--set", *overrides, "override a value of the run's config")->type_name("KEY=VALUE");
  cmd->callback([request, data, overrides] {
    ExperimentConfig config = train::run_config(request->run_dir, *overrides);
    data->apply(config);
    request->sources.annotations_dir = data->annotations_dir;
    request->sources.raw_dir = data->raw_dir;
    const auto s = train::calibrate_run(config, *request);
    std::printf("calibrated %d backbones on %d training frames in %.1f s; wrote %s\n", s.backbones, s.images,
                s.seconds, s.path.c_str());
    if (s.check) std::printf("%s\n", train::check_json(*s.check).c_str());
  });
}

}  // namespace toi::app
