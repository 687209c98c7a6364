// `toi dataset stats|split`: statistics of an annotation set (the paper's Table 1 columns) and
// the train/test split file of a run.
#include <filesystem>
#include <iostream>
#include <sstream>

#include "common.h"
#include "data/dataset.h"
#include "data/split.h"
#include "data/stats.h"

namespace toi::app {
namespace {

struct DatasetArgs {
  ConfigOptions config;
  DataOptions data;
  bool json = false;
  std::string out;
};

ExperimentConfig resolve(const DatasetArgs& args) {
  ExperimentConfig config = args.config.resolve();
  args.data.apply(config);
  return config;
}

void run_stats(const DatasetArgs& args) {
  const ExperimentConfig config = resolve(args);
  const auto drives = data::load_drives(args.data.annotations_dir, args.data.raw_dir, config.data);
  const auto stats = data::compute_stats(drives);
  std::cout << (args.json ? data::stats_to_json(stats) : data::stats_table(stats));
}

void run_split(const DatasetArgs& args) {
  const ExperimentConfig config = resolve(args);
  const auto drives = data::load_drives(args.data.annotations_dir, args.data.raw_dir, config.data);
  const data::Split split = data::make_split(drives, config.data);
  const auto& d = config.data;
  std::ostringstream comment;
  comment << "annotations=" << args.data.annotations_dir << " format=" << d.format << "\n"
          << "split=" << d.split << " seed=" << d.split_seed << " train_fraction=" << d.train_fraction;
  if (d.split == "drives" && !d.test_drives.empty()) {
    comment << " test_drives=";
    for (size_t i = 0; i < d.test_drives.size(); ++i) comment << (i ? "," : "") << d.test_drives[i];
  }
  data::write_split(split, args.out, comment.str());
  const std::filesystem::path out(args.out);
  write_resolved_config(config, out.has_parent_path() ? out.parent_path().string() : ".");
  const size_t n = split.train.size() + split.test.size();
  std::cout << "wrote " << args.out << ": " << split.train.size() << " train / "
            << split.test.size() << " test clips of " << n << " ("
            << (n ? 100.0 * static_cast<double>(split.train.size()) / static_cast<double>(n) : 0.0)
            << " % train, split=" << d.split << ", seed " << d.split_seed << ")\n";
}

}  // namespace

void add_dataset_command(CLI::App& app) {
  auto* dataset = app.add_subcommand("dataset", "Inspect an annotation set and make train/test splits");
  dataset->require_subcommand(1);

  auto stats_args = std::make_shared<DatasetArgs>();
  auto* stats = dataset->add_subcommand(
      "stats",
      "Print the paper's Table 1 columns (drives, annotated frames, objects, important, degenerate "
      "boxes, tracks) per drive and in total");
  stats_args->data.add_to(*stats);
  stats_args->config.add_to(*stats);
  stats->add_flag("--json", stats_args->json,
                  "print JSON: drives, frames, objects, important, degenerate, tracks, per_drive");
  stats->callback([stats_args] { run_stats(*stats_args); });

  auto split_args = std::make_shared<DatasetArgs>();
  auto* split = dataset->add_subcommand(
      "split",
      "Compute the train/test split (data.split = frames | drives, data.split_seed, "
      "data.train_fraction, data.test_drives) and write it as `train|test DRIVE FRAME` lines; "
      "the resolved config is written beside it");
  split_args->data.add_to(*split);
  split_args->config.add_to(*split);
  split->add_option("--out", split_args->out, "split file to write (atomically)")->required();
  split->callback([split_args] { run_split(*split_args); });
}

}  // namespace toi::app
