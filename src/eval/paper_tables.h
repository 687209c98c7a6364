#pragma once
// The paper's reported figures (Tables 2-7 of the NeurIPS 2024 paper), as data, and the
// layout that prints an ablation table with our numbers beside the paper's.
// Standard library only.
#include <optional>
#include <string>
#include <vector>

#include "eval/metrics.h"

namespace toi::eval {

// Table 2: comparison with baselines. Figures in percent; NaN where the paper prints "-".
struct PaperComparisonRow {
  std::string method;
  double toi_ap, toi_f1, toi_acc;
  double ohnbar_ap, ohnbar_f1, ohnbar_acc;
  double ms_per_clip;
};
const std::vector<PaperComparisonRow>& paper_table2();
const PaperComparisonRow& paper_ours();  // the paper's own model ("Ours")

// Tables 3-7: ablations on TOI. Each row is a configuration (check marks or a parameter
// setting) with the paper's AP and F1 in percent. Our configs for row k of table n live in
// configs/ablation/table<n>_row<k>.yaml (k from 1).
struct PaperAblationRow {
  std::string label;               // "#1" .. or "a = 1, b = 2.5"
  std::vector<bool> marks;         // one per PaperAblationTable::columns (empty for table 7)
  double ap, f1;
};
struct PaperAblationTable {
  int number = 0;
  std::string caption;
  std::vector<std::string> columns;  // switch columns, e.g. {"BU", "TRG", "DISG"}
  std::vector<PaperAblationRow> rows;
};
// Throws toi::Error for a number outside 3..7.
const PaperAblationTable& paper_ablation_table(int number);

// The table in the paper's layout: Method | switch columns | paper AP F1 | ours AP F1 Acc
// objects; rows without a result (not run) show "-".
std::string format_ablation_table(const PaperAblationTable& table,
                                  const std::vector<std::optional<Metrics>>& ours);

}  // namespace toi::eval
