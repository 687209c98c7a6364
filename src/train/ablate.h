#pragma once
// `toi ablate --table N`: trains and evaluates every row of the paper's Table N (2-7) from
// configs/ablation/table<N>_row<K>.yaml and prints the table in the paper's layout with our
// numbers beside the paper's (Table 2: the baselines, src/model/baselines and the saliency row,
// with the paper's TOI and Ohn-Bar figures and speed, our mean ± std over seeds and ms/clip). Rows run one after another into OUT/table<N>_row<K>/ (ordinary run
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
  std::vector<int> rows;    // the rows to run, 1-based (empty: every row); the others are left blank
  int seeds = 1;            // K > 1: every row with train.seed + 0 .. K-1 into OUT/table<N>_row<R>/seed<S>/
                            // (deterministic kinds once); tables report the mean (Table 2: mean ± std)
  // Table 2's speed column: each row's forward time per clip (random weights and inputs, `toi
  // bench` style: warm-up then the median), at the row file's keys over speed_config (empty: the
  // row's own training config) with speed_overrides.
  std::string speed_config;
  std::vector<std::string> speed_overrides;
  int speed_objects = 5;    // N of the timed clip
  int speed_repetitions = 3;
  bool progress = true;
};

struct AblationRow {
  size_t index = 0;         // 0-based row of the table
  std::string config_file;
  std::string run_dir;
  eval::Metrics test;       // on the test split of the row's run (seeds > 1: AP, F1, Acc are the means)
  std::vector<eval::Metrics> seeds;  // per seed
  double ms_per_clip = 0;   // Table 2: forward time per clip (NaN: not timed)
};

struct AblateResult {
  std::vector<AblationRow> rows;
  std::string table;        // the formatted table (also written to OUT/table<N>.md)
};

// The row config files of a table, in order (only `rows`, 1-based, when given: the others are
// empty strings); throws toi::Error naming the first missing one, or a row the table lacks.
std::vector<std::string> ablation_row_files(int table, const std::string& ablation_dir,
                                            const std::vector<int>& rows = {});

AblateResult run_ablation(const AblateRequest& request);

}  // namespace toi::train
