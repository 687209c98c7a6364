#include "eval/per_rule.h"

#include <algorithm>
#include <set>

#include "core/error.h"
#include "eval/bootstrap.h"

namespace toi::eval {
namespace {

// The rules with an important object, in `order` first, then alphabetically.
std::vector<std::string> groups_of(const std::vector<ScoredObject>& objects, const std::vector<std::string>& rules,
                                   const std::vector<std::string>& order) {
  std::set<std::string> present;
  for (size_t i = 0; i < objects.size(); ++i)
    if (objects[i].label == 1 && rules[i] != "none") present.insert(rules[i]);
  std::vector<std::string> out;
  for (const auto& r : order)
    if (present.erase(r)) out.push_back(r);
  out.insert(out.end(), present.begin(), present.end());
  return out;
}

}  // namespace

std::vector<ScoredObject> rule_group(const std::vector<ScoredObject>& objects, const std::vector<std::string>& rules,
                                     const std::string& rule) {
  std::vector<ScoredObject> group;
  for (size_t i = 0; i < objects.size(); ++i)
    if (objects[i].label != 1 || rules[i] == rule) group.push_back(objects[i]);
  return group;
}

std::vector<RuleMetrics> evaluate_per_rule(const std::vector<ScoredObject>& objects,
                                           const std::vector<std::string>& rules, const EvalConfig& config,
                                           const std::vector<std::string>& rule_order) {
  if (rules.size() != objects.size())
    throw Error("evaluate_per_rule: " + std::to_string(rules.size()) + " rules for " +
                std::to_string(objects.size()) + " objects");
  std::vector<RuleMetrics> out;
  for (const auto& rule : groups_of(objects, rules, rule_order)) {
    const std::vector<ScoredObject> group = rule_group(objects, rules, rule);
    std::vector<double> scores;
    std::vector<int> labels;
    for (const auto& o : group) {
      scores.push_back(o.score);
      labels.push_back(o.label);
    }
    RuleMetrics m;
    m.rule = rule;
    m.metrics = compute_metrics(scores, labels, config.threshold);
    if (config.bootstrap > 0) {
      BootstrapOptions options;
      options.resamples = config.bootstrap;
      options.seed = static_cast<uint64_t>(config.bootstrap_seed);
      m.ap_ci95 = bootstrap_ap_ci(group, options);
    }
    out.push_back(std::move(m));
  }
  return out;
}

}  // namespace toi::eval
