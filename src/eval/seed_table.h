#pragma once
// What an ablation's rows mean beyond their mean AP: for rows trained with K seeds on the same
// drives, each row's seed-mean AP with its drive-and-seed bootstrap 95 % CI, its difference to a
// reference row with the paired CI (eval/bootstrap.h), and the seed-mean AP of each rule group
// on synthetic sets (eval/per_rule.h). `toi ablate --seeds K` prints it below the paper's layout.
// Standard library only.
#include <string>
#include <vector>

#include "eval/bootstrap.h"
#include "eval/report.h"

namespace toi::eval {

struct SeededRow {
  std::string label;                                // e.g. "#4"
  std::vector<std::vector<ScoredObject>> seeds;     // per seed: the test objects it scored
  std::vector<std::vector<RuleMetrics>> per_rule;   // per seed (empty without rule side files)
  std::vector<std::vector<std::string>> rules;      // per seed, per object of `seeds`: the deciding rule
};

// One rule group's paired difference AP(reference) - AP(row): the group is the rule's important
// objects and every unimportant object (eval/per_rule.h), the interval the paired drive-and-seed
// bootstrap of bootstrap_seeds_ap_difference_ci on those subsets.
struct RuleDifference {
  std::string rule;
  double mean = 0;  // over seeds
  Interval ci95;
};

struct SeededRowStats {
  double ap_mean = 0, ap_std = 0;   // over seeds (std: sample, 0 for one seed)
  Interval ap_ci95;                 // bootstrap_seeds_ap_ci
  Interval diff_ci95;               // vs the reference row (undefined for the reference itself)
  double diff_mean = 0;             // mean over seeds of AP(row) - AP(reference)
  std::vector<std::pair<std::string, double>> rule_ap;  // rule -> seed-mean AP of its group
};

// reference: index of the row the differences are taken against (the first row by default).
std::vector<SeededRowStats> seeded_row_stats(const std::vector<SeededRow>& rows, const BootstrapOptions& options,
                                             size_t reference = 0);
// Per row (empty for the reference itself and for rows without `rules`): the rule groups'
// paired differences to the reference row, e.g. the full model (the last row of Tables 3-6), so
// "removing module X lowers the AP of X's rule" reads as a positive interval.
std::vector<std::vector<RuleDifference>> rule_differences(const std::vector<SeededRow>& rows,
                                                          const BootstrapOptions& options, size_t reference);
// Markdown: row | AP(reference) - AP(row) of rule 1 [paired 95 % CI] | ...
std::string rule_difference_table(const std::vector<SeededRow>& rows,
                                  const std::vector<std::vector<RuleDifference>>& differences, size_t reference);

// Markdown: row | seeds | AP mean ± std | 95 % CI | AP - reference [paired 95 % CI] | AP per rule ...
std::string seeded_table(const std::vector<SeededRow>& rows, const std::vector<SeededRowStats>& stats,
                         size_t reference = 0);

}  // namespace toi::eval
