// `toi synth`: generates the synthetic driving world (KITTI raw + TOI layout, lane / semantic /
// flow ground truth, label provenance), optionally with a contact sheet and statistics.
#include <iostream>

#include "common.h"
#include "synth/generate.h"

namespace toi::app {
namespace {

struct SynthArgs {
  ConfigOptions config;
  std::string out;
  int drives = -1, frames = -1, seed = -1;  // -1: the config's value
  std::vector<std::string> scenarios;
  bool flow = false, preview = false, stats = false, json = false, quiet = false;
};

void run_synth(const SynthArgs& args) {
  ExperimentConfig config = args.config.resolve();
  synth::SynthConfig& s = config.synth;
  if (args.drives >= 0) s.drives = args.drives;
  if (args.frames >= 0) s.frames = args.frames;
  if (args.seed >= 0) s.seed = args.seed;
  if (!args.scenarios.empty()) s.scenarios = args.scenarios;
  if (args.flow) s.flow = true;
  synth::GenerateOptions options;
  options.preview = args.preview;
  options.progress = !args.quiet;
  const synth::SynthStats stats = synth::generate(s, args.out, options);
  write_resolved_config(config, args.out);
  if (args.json) {
    std::cout << synth::stats_json(stats);
  } else {
    if (args.stats) std::cout << synth::stats_text(stats);
    std::cout << "wrote " << stats.drives << " drives x " << s.frames << " frames to " << args.out
              << " in " << stats.seconds << " s"
              << (args.preview ? " (contact sheet: " + args.out + "/preview.png)" : std::string()) << "\n";
  }
}

}  // namespace

void add_synth_command(CLI::App& app) {
  auto* cmd = app.add_subcommand(
      "synth", "Generate the synthetic driving world: KITTI-like drives with TOI labels from explicit rules");
  auto args = std::make_shared<SynthArgs>();
  args->config.add_to(*cmd);
  cmd->add_option("--out", args->out, "output folder (raw/, annotations/toi/, lanes/, semantic/, flow/)")->required();
  cmd->add_option("--drives", args->drives, "number of drives (default: synth.drives)")->check(CLI::Range(1, 9999));
  cmd->add_option("--frames", args->frames, "frames per drive, 10 FPS (default: synth.frames)")->check(CLI::Range(1, 100000));
  cmd->add_option("--seed", args->seed, "world seed (default: synth.seed)")->check(CLI::NonNegativeNumber);
  cmd->add_option("--scenarios", args->scenarios,
                  "scenario families (comma separated): following traffic oncoming parked pedestrians "
                  "cyclists intersection (default: all)")
      ->delimiter(',');
  cmd->add_flag("--flow", args->flow, "also write the true optical flow (.flo, 3.7 MB a frame)");
  cmd->add_flag("--preview", args->preview, "write OUT/preview.png, a contact sheet with boxes by label");
  cmd->add_flag("--stats", args->stats, "print the class balance and how many labels each rule decided");
  cmd->add_flag("--json", args->json, "print the statistics as JSON");
  cmd->add_flag("--quiet", args->quiet, "no progress bar");
  cmd->callback([args] { run_synth(*args); });
}

}  // namespace toi::app
