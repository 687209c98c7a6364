#pragma once
// `toi ablate --table N`: trains and evaluates every row of the paper's Table N (3-7) from
// configs/ablation/table<N>_row<K>.yaml and prints the table in the paper's layout with our
// numbers beside the paper's. Rows run one after another into OUT/table<N>_row<K>/ (ordinary run
// folders); a row whose run folder already has a checkpoint is resumed (a finished one is only
// evaluated again), so an interrupted ablation continues where it stopped.
#include <optional>
#include <string>
#include <vector>

#include "eval/metrics.h"
#include "train/run_data.h"

namespace toi::train {

struct AblateRequest {
  int table = 3;
  std::string ablation_dir = "configs/ablation";  // where table<N>_row<K>.yaml live
  std::string base_config;  // empty: each row file as it is (with its `inherit:`); else the row
                            // file's own keys are applied over this file instead
  std::vector<std::string> overrides;  // --set, applied on top of every row (e.g. tiny sizes)
  DataSources sources;
  std::string out_dir;      // OUT
  bool progress = true;
};

struct AblationRow {
  std::string config_file;
  std::string run_dir;
  eval::Metrics test;       // on the test split of the row's run
};

struct AblateResult {
  std::vector<AblationRow> rows;
  std::string table;        // the formatted table (also written to OUT/table<N>.md)
};

// The row config files of a table, in order; throws toi::Error naming the first missing one.
std::vector<std::string> ablation_row_files(int table, const std::string& ablation_dir);

AblateResult run_ablation(const AblateRequest& request);

}  // namespace toi::train
