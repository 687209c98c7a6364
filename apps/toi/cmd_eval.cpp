// `toi eval`: scores a trained run per drive and overall; PR curve, report, scores CSV.
#include <iostream>

#include "common.h"
#include "train/evaluate_run.h"

namespace toi::app {

namespace {

// One line on the reasons: agreement with the rules (synthetic sets) or where they are.
void print_reasons(const train::EvalRunResult& result) {
  if (result.reasons_method.empty()) {
    if (!result.reasons_skipped.empty()) std::cout << "reasons: none (" << result.reasons_skipped << ")\n";
    return;
  }
  const auto& overall = result.reason_report.overall;
  std::cout << "reasons (" << result.reasons_method << "): ";
  if (overall.objects > 0)
    std::cout << "agree with the rules on " << eval::format_percent(overall.agreement) << " % "
              << eval::format_interval(overall.ci95) << " of " << overall.objects << " important objects (chance "
              << eval::format_percent(overall.chance) << " %); ";
  std::cout << result.out_dir << "/reasons.md\n";
}

// One line on the calibration: the ECE of the scores, and of the model's own before the map.
std::string calibration_line(const eval::CalibrationReport& c) {
  std::string line = "ECE " + eval::format_percent(c.ece) + " % (" + std::to_string(c.bins.size()) + " bins)";
  if (c.method == "none") return line + ", uncalibrated scores (eval.calibration none)";
  return line + " after the " + c.method + " calibration, " + eval::format_percent(c.ece_uncalibrated) +
         " % before (AP unchanged)";
}

}  // namespace

void add_eval_command(CLI::App& app) {
  auto* cmd = app.add_subcommand(
      "eval",
      "Evaluate a trained run: AP, F1, Acc per drive and overall; writes OUT/report.md (beside "
      "the paper's Table 2), OUT/pr_curve.png, OUT/scores.csv, OUT/metrics.json "
      "(OUT = RUN/eval for the test split), OUT/reliability.png and the ECE (before and after eval.calibration), "
      "and with eval.reasons OUT/reasons.{md,json,csv}: each "
      "object's top cue or guidance factor, checked against a synthetic set's rules (docs/reasons.md)");
  auto run = std::make_shared<std::string>();
  auto data = std::make_shared<DataOptions>();
  auto cache = std::make_shared<std::string>();
  auto split = std::make_shared<std::string>("test");
  auto out = std::make_shared<std::string>();
  auto overrides = std::make_shared<std::vector<std::string>>();
  auto json = std::make_shared<bool>(false);
  auto quiet = std::make_shared<bool>(false);
  cmd->add_option("--run", *run, "run folder made by `toi train`")->required()->check(CLI::ExistingDirectory);
  data->add_to(*cmd);
  cmd->add_option("--cache", *cache, "prepared inputs made by `toi prepare` (needed unless image-free)")
      ->check(CLI::ExistingDirectory);
  cmd->add_option("--split", *split,
                  "train | test (of RUN/split.txt) | all (every annotated frame of the drives)")
      ->check(CLI::IsMember({"train", "test", "all"}));
  cmd->add_option("--out", *out, "output folder (default RUN/eval, RUN/eval-train, RUN/eval-all)");
  cmd->add_option("--set", *overrides, "override a value of the run's config, e.g. eval.threshold=0.4")
      ->type_name("KEY=VALUE");
  cmd->add_flag("--json", *json, "print the metrics as JSON (ap, f1, acc, objects, per_drive, ...)");
  cmd->add_flag("--quiet", *quiet, "no progress bar");
  cmd->callback([run, data, cache, split, out, overrides, json, quiet] {
    ExperimentConfig config = train::run_config(*run, *overrides);
    data->apply(config);
    train::EvalRequest request;
    request.run_dir = *run;
    request.sources = {data->annotations_dir, data->raw_dir, *cache};
    request.split = *split;
    request.out_dir = *out;
    request.progress = !*quiet && !*json;
    const auto result = train::evaluate_run(config, request);
    if (*json) {
      std::cout << train::evaluation_json(result.evaluation, *split, &result.calibration) << "\n";
      return;
    }
    std::cout << eval::metrics_table(result.evaluation) << "\n"
              << "AP 95 % CI " << eval::format_interval(result.evaluation.ap_ci95)
              << " (bootstrap over " << result.evaluation.per_drive.size() << " drives, "
              << result.evaluation.ap_ci95.resamples << " resamples); "
              << eval::mean_drive_ap_text(result.evaluation) << "\n"
              << calibration_line(result.calibration) << "\n"
              << result.clips << " clips in " << result.seconds << " s; report "
              << result.out_dir << "/report.md\n";
    print_reasons(result);
  });
}

}  // namespace toi::app
