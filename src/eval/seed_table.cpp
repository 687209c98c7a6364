#include "eval/seed_table.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>

#include "eval/metrics.h"
#include "eval/per_rule.h"

namespace toi::eval {
namespace {

double pooled_ap(const std::vector<ScoredObject>& objects) {
  std::vector<double> scores;
  std::vector<int> labels;
  for (const auto& o : objects) scores.push_back(o.score), labels.push_back(o.label);
  return average_precision(scores, labels);
}

void mean_std(const std::vector<double>& v, double& mean, double& stdev) {
  mean = stdev = 0;
  if (v.empty()) return;
  for (double x : v) mean += x;
  mean /= static_cast<double>(v.size());
  if (v.size() < 2) return;
  for (double x : v) stdev += (x - mean) * (x - mean);
  stdev = std::sqrt(stdev / static_cast<double>(v.size() - 1));
}

// Rule -> seed-mean AP of its group (over the seeds where the group exists).
std::vector<std::pair<std::string, double>> rule_means(const std::vector<std::vector<RuleMetrics>>& per_seed) {
  std::vector<std::string> order;
  std::map<std::string, std::vector<double>> values;
  for (const auto& seed : per_seed)
    for (const auto& r : seed) {
      if (!values.count(r.rule)) order.push_back(r.rule);
      values[r.rule].push_back(r.metrics.ap);
    }
  std::vector<std::pair<std::string, double>> out;
  for (const auto& rule : order) {
    double mean = 0, stdev = 0;
    mean_std(values[rule], mean, stdev);
    out.emplace_back(rule, mean);
  }
  return out;
}

// Seed by seed, the objects of one rule group (eval/per_rule.h).
std::vector<std::vector<ScoredObject>> seeded_rule_group(const SeededRow& row, const std::string& rule) {
  std::vector<std::vector<ScoredObject>> out;
  for (size_t s = 0; s < row.seeds.size(); ++s) out.push_back(rule_group(row.seeds[s], row.rules[s], rule));
  return out;
}

// The rules with an important object in the row's first seed, in its per-rule order.
std::vector<std::string> group_rules(const SeededRow& row) {
  std::vector<std::string> out;
  if (!row.per_rule.empty())
    for (const auto& r : row.per_rule.front()) out.push_back(r.rule);
  return out;
}

std::string pct(double v, const char* fmt = "%.1f") {
  if (std::isnan(v)) return "n/a";
  char buf[32];
  std::snprintf(buf, sizeof buf, fmt, 100.0 * v);
  return buf;
}

}  // namespace

std::vector<SeededRowStats> seeded_row_stats(const std::vector<SeededRow>& rows, const BootstrapOptions& options,
                                             size_t reference) {
  std::vector<SeededRowStats> out;
  for (size_t k = 0; k < rows.size(); ++k) {
    const SeededRow& row = rows[k];
    SeededRowStats s;
    std::vector<double> aps, diffs;
    for (size_t i = 0; i < row.seeds.size(); ++i) {
      aps.push_back(pooled_ap(row.seeds[i]));
      if (k != reference && i < rows[reference].seeds.size()) diffs.push_back(aps.back() - pooled_ap(rows[reference].seeds[i]));
    }
    mean_std(aps, s.ap_mean, s.ap_std);
    double unused = 0;
    mean_std(diffs, s.diff_mean, unused);
    s.ap_ci95 = bootstrap_seeds_ap_ci(row.seeds, options);
    s.diff_ci95 = {std::nan(""), std::nan(""), 0};
    if (k != reference && row.seeds.size() == rows[reference].seeds.size())
      s.diff_ci95 = bootstrap_seeds_ap_difference_ci(row.seeds, rows[reference].seeds, options);
    s.rule_ap = rule_means(row.per_rule);
    out.push_back(std::move(s));
  }
  return out;
}

std::vector<std::vector<RuleDifference>> rule_differences(const std::vector<SeededRow>& rows,
                                                          const BootstrapOptions& options, size_t reference) {
  std::vector<std::vector<RuleDifference>> out(rows.size());
  if (reference >= rows.size() || rows[reference].rules.empty()) return out;
  const SeededRow& ref = rows[reference];
  for (size_t k = 0; k < rows.size(); ++k) {
    if (k == reference || rows[k].rules.size() != ref.seeds.size() || rows[k].seeds.size() != ref.seeds.size()) continue;
    for (const auto& rule : group_rules(ref)) {
      const auto a = seeded_rule_group(ref, rule), b = seeded_rule_group(rows[k], rule);
      RuleDifference d{rule, 0, bootstrap_seeds_ap_difference_ci(a, b, options)};
      for (size_t s = 0; s < a.size(); ++s) d.mean += (pooled_ap(a[s]) - pooled_ap(b[s])) / static_cast<double>(a.size());
      out[k].push_back(d);
    }
  }
  return out;
}

std::string rule_difference_table(const std::vector<SeededRow>& rows,
                                  const std::vector<std::vector<RuleDifference>>& differences, size_t reference) {
  if (reference >= rows.size()) return "";
  std::vector<std::vector<std::string>> table{{"row"}};
  for (const auto& rule : group_rules(rows[reference]))
    table[0].push_back("AP " + rule + ": " + rows[reference].label + " - row [paired 95 % CI]");
  for (size_t k = 0; k < rows.size(); ++k) {
    if (differences[k].empty()) continue;
    std::vector<std::string> c{rows[k].label};
    for (const auto& d : differences[k]) c.push_back(pct(d.mean, "%+.1f") + " " + format_interval(d.ci95));
    table.push_back(std::move(c));
  }
  return table.size() > 1 ? aligned_table(table) : "";
}

std::string seeded_table(const std::vector<SeededRow>& rows, const std::vector<SeededRowStats>& stats,
                         size_t reference) {
  std::vector<std::string> rules;
  for (const auto& s : stats)
    for (const auto& [rule, ap] : s.rule_ap)
      if (std::find(rules.begin(), rules.end(), rule) == rules.end()) rules.push_back(rule);
  const std::string ref = rows.empty() ? "" : rows[reference].label;
  std::vector<std::vector<std::string>> table{{"row", "seeds", "AP mean ± std", "95 % CI (drives x seeds)",
                                               "AP - " + ref + " [paired 95 % CI]"}};
  for (const auto& r : rules) table[0].push_back("AP " + r);
  for (size_t k = 0; k < rows.size(); ++k) {
    const auto& s = stats[k];
    std::vector<std::string> c{rows[k].label, std::to_string(rows[k].seeds.size()),
                               pct(s.ap_mean) + " ± " + pct(s.ap_std), format_interval(s.ap_ci95)};
    c.push_back(k == reference ? "-" : pct(s.diff_mean, "%+.1f") + " " + format_interval(s.diff_ci95));
    for (const auto& r : rules) {
      std::string cell = "-";
      for (const auto& [rule, ap] : s.rule_ap)
        if (rule == r) cell = pct(ap);
      c.push_back(cell);
    }
    table.push_back(std::move(c));
  }
  return aligned_table(table);
}

}  // namespace toi::eval
