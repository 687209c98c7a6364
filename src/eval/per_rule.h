#pragma once
// Metrics per rule group of a synthetic set (the rule side files of `toi synth`,
// data/rule_labels.h): for each rule that decided at least one important label, the subset made
// of those important objects and of every unimportant object scored (whatever rule made them
// unimportant), with AP / F1 / Acc at the threshold and the drive-bootstrap CI of the AP. A
// module that masters its rule shows in its group even when the overall AP mixes all rules.
// Standard library only.
#include <string>
#include <vector>

#include "eval/config.h"
#include "eval/report.h"

namespace toi::eval {

// The objects of one rule group: those whose important label `rule` decided (rules[i] == rule)
// and every unimportant object, in their order.
std::vector<ScoredObject> rule_group(const std::vector<ScoredObject>& objects, const std::vector<std::string>& rules,
                                     const std::string& rule);

// rules[i]: the rule that decided objects[i]'s label (`none` and unknown rules are never a group,
// but their unimportant objects are negatives of every group). Groups in the order of
// `rule_order`, then any other rule alphabetically; a rule with no important object is left out.
// Throws toi::Error when rules and objects differ in length.
std::vector<RuleMetrics> evaluate_per_rule(const std::vector<ScoredObject>& objects,
                                           const std::vector<std::string>& rules, const EvalConfig& config,
                                           const std::vector<std::string>& rule_order = {});

}  // namespace toi::eval
