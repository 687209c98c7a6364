#include "eval/reasons.h"

#include <algorithm>
#include <cmath>
#include <map>

#include "eval/report.h"

namespace toi::eval {
namespace {

using Accepted = std::vector<std::pair<std::string, std::vector<std::string>>>;

const std::vector<std::string>* accepted_by(const Accepted& table, const std::string& rule) {
  for (const auto& [r, reasons] : table)
    if (r == rule) return &reasons;
  return nullptr;
}

bool accepts(const std::vector<std::string>& accepted, const std::string& reason) {
  return std::find(accepted.begin(), accepted.end(), reason) != accepted.end();
}

// Per drive: (agreeing, checked) of the objects `in_row` selects.
struct Counts {
  int64_t agree = 0, checked = 0;
};

// The drive bootstrap of the pooled agreement (eval/bootstrap.h); NaN without resamples.
Interval drive_bootstrap(const std::map<std::string, Counts>& per_drive, const BootstrapOptions& options) {
  std::vector<Counts> drives;
  for (const auto& [id, c] : per_drive)
    if (c.checked > 0) drives.push_back(c);
  if (options.resamples <= 0) return {std::nan(""), std::nan(""), 0};
  return bootstrap_drives_ci(
      static_cast<int>(drives.size()),
      [&](const std::vector<int>& counts) {
        Counts sum;
        for (size_t d = 0; d < drives.size(); ++d) {
          sum.agree += counts[d] * drives[d].agree;
          sum.checked += counts[d] * drives[d].checked;
        }
        return static_cast<double>(sum.agree) / static_cast<double>(sum.checked);
      },
      options);
}

double ratio(int64_t a, int64_t b) { return b > 0 ? static_cast<double>(a) / static_cast<double>(b) : std::nan(""); }

// The objects of the check: important, with a rule of the table.
std::vector<const ReasonedObject*> checked_objects(const std::vector<ReasonedObject>& objects, const Accepted& table) {
  std::vector<const ReasonedObject*> out;
  for (const auto& o : objects)
    if (o.label == 1 && accepted_by(table, o.rule)) out.push_back(&o);
  return out;
}

ReasonAgreement agreement_row(const std::string& rule, const std::vector<const ReasonedObject*>& checked,
                              const Accepted& table, double threshold, const BootstrapOptions& options) {
  ReasonAgreement row;
  row.rule = rule;
  if (rule != "overall") row.accepted = *accepted_by(table, rule);
  std::map<std::string, Counts> per_drive;
  Counts all;
  int64_t found = 0;
  for (const auto* o : checked) {
    if (rule != "overall" && o->rule != rule) continue;
    found += o->score >= threshold;
    const bool agree = accepts(*accepted_by(table, o->rule), o->reason);
    Counts& c = per_drive[o->drive_id];
    c.checked += 1;
    c.agree += agree;
    all.checked += 1;
    all.agree += agree;
  }
  row.objects = all.checked;
  row.agreement = ratio(all.agree, all.checked);
  row.found = ratio(found, all.checked);
  row.ci95 = drive_bootstrap(per_drive, options);
  return row;
}

}  // namespace

const Accepted& rule_reasons(ReasonKind kind) {
  static const Accepted box = {{"bottom_up", {"distance", "closing", "lateral"}},
                               {"semantic_context", {"path"}},
                               {"traffic_rule", {"path"}},
                               {"intention", {"turn"}},
                               {"static_roadside", {"lateral"}}};
  static const Accepted guidance = {{"bottom_up", {"bottom_up"}},
                                    {"semantic_context", {"semantic"}},
                                    {"traffic_rule", {"traffic_rule"}},
                                    {"intention", {"intention"}},
                                    {"static_roadside", {"bottom_up"}}};
  return kind == ReasonKind::kBoxCues ? box : guidance;
}

ReasonReport reason_report(const std::vector<ReasonedObject>& objects, ReasonKind kind, double threshold,
                           const BootstrapOptions& options) {
  const Accepted& table = rule_reasons(kind);
  const auto checked = checked_objects(objects, table);
  ReasonReport report;
  std::map<std::string, int64_t> given, expected;  // reasons given / accepted, over the checked objects
  std::map<std::string, int> drives;
  for (const auto* o : checked) {
    ++given[o->reason];
    for (const auto& r : *accepted_by(table, o->rule)) ++expected[r];
    drives[o->drive_id] = 1;
  }
  report.drives = static_cast<int>(drives.size());
  for (const auto& [rule, accepted] : table) {
    ReasonAgreement row = agreement_row(rule, checked, table, threshold, options);
    if (row.objects == 0) continue;
    int64_t in_rule = 0;
    for (const auto& [reason, n] : given)
      if (accepts(accepted, reason)) in_rule += n;
    row.chance = ratio(in_rule, static_cast<int64_t>(checked.size()));
    report.per_rule.push_back(std::move(row));
  }
  report.overall = agreement_row("overall", checked, table, threshold, options);
  int64_t best = 0;
  for (const auto& [reason, n] : expected)
    if (n > best) best = n, report.best_constant = reason;
  report.overall.chance = ratio(best, static_cast<int64_t>(checked.size()));
  std::map<std::string, int64_t> important;
  for (const auto& o : objects)
    if (o.score >= threshold) ++important[o.reason], ++report.scored_important;
  report.important_reasons.assign(important.begin(), important.end());
  std::stable_sort(report.important_reasons.begin(), report.important_reasons.end(),
                   [](const auto& a, const auto& b) { return a.second > b.second; });
  return report;
}

std::string reasons_markdown(const ReasonReport& report, const std::string& method) {
  std::string md = "# Reasons\n\nMethod: " + method + ". Important objects (label 1) whose rule is known, " +
                   std::to_string(report.overall.objects) + " on " + std::to_string(report.drives) +
                   " drive(s); CI: drive bootstrap (" + std::to_string(report.overall.ci95.resamples) +
                   " resamples). Chance per rule: the share of all reasons given that the rule accepts; "
                   "overall: the best constant answer ('" + report.best_constant + "'). Found: the share "
                   "the model scores important.\n\n";
  std::vector<std::vector<std::string>> rows = {{"rule", "accepts", "objects", "found", "agreement", "95 % CI", "chance"}};
  auto add = [&](const ReasonAgreement& r) {
    std::string accepted;
    for (const auto& a : r.accepted) accepted += (accepted.empty() ? "" : ", ") + a;
    rows.push_back({r.rule, accepted.empty() ? "-" : accepted, std::to_string(r.objects), format_percent(r.found),
                    format_percent(r.agreement), format_interval(r.ci95), format_percent(r.chance)});
  };
  for (const auto& r : report.per_rule) add(r);
  add(report.overall);
  md += aligned_table(rows) + "\n## Reasons of the objects scored important\n\n";
  std::vector<std::vector<std::string>> dist = {{"reason", "objects", "share"}};
  for (const auto& [reason, n] : report.important_reasons)
    dist.push_back({reason.empty() ? "none" : reason, std::to_string(n), format_percent(ratio(n, report.scored_important))});
  md += aligned_table(dist);
  return md;
}

}  // namespace toi::eval
