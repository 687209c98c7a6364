#pragma once
// The synthetic world's label provenance, one side file per drive beside the TOI annotations
// (`toi synth` writes DIR/annotations/rules/XXXX.txt; docs/synth.md):
//
//   # frame obj_id label rule noise_flipped straight no_solid sidewalk
//   12 7 1 traffic_rule 0 1 0 1
//
// label is the TOI file's label (after label noise); rule is the rule that decided it
// (bottom_up | traffic_rule | semantic_context | static_roadside | intention), or `none` where
// no rule made a case of the object (a vehicle that is not ahead in the ego's lane, not cutting
// in, oncoming, crossing or parked: unimportant by default). The last three columns are
// counterfactual labels of the rules (without noise): the label had the ego gone straight (yaw
// rate 0), had the marking beside an oncoming vehicle been dashed instead of solid, and had a
// person or cyclist been on the sidewalk instead of the road. Rows are sorted by (frame, obj_id),
// one per object and frame.
#include <map>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace toi::data {

struct RuleLabel {
  int frame = 0;
  int obj_id = 0;
  int label = 0;
  std::string rule;          // one of rule_label_names()
  bool noise_flipped = false;
  int straight = 0, no_solid = 0, sidewalk = 0;  // counterfactual labels
};

// bottom_up, traffic_rule, semantic_context, static_roadside, intention, none.
const std::vector<std::string>& rule_label_names();

// The side file's text (header comment, then one line per row, in the given order).
std::string format_rule_labels(const std::vector<RuleLabel>& rows);
// Reads it back. Throws toi::Error(origin, line, ...) on a wrong column count, a label or flag
// that is not 0/1, an unknown rule, a negative frame or id, a repeated (frame, obj_id) or rows
// out of (frame, obj_id) order.
std::vector<RuleLabel> parse_rule_labels(std::string_view text, const std::string& origin);

// One drive's side file read into (frame, obj_id) -> its row; throws as parse_rule_labels, or
// toi::Error naming the file when it cannot be read.
using RuleRows = std::map<std::pair<int, int>, RuleLabel>;
RuleRows read_rule_rows(const std::string& path);

// DIR/annotations/rules for the annotation folder DIR/annotations/toi: where toi synth writes
// their side files.
std::string rules_dir_beside(const std::string& annotations_dir);

// The world a guidance factor's counterfactual changes (train.counterfactual_weight):
//   kStraight   the ego goes straight (the `straight` column): intention
//   kSidewalk   a person or cyclist on the sidewalk (the `sidewalk` column): semantic context
//   kSolidLine  a solid centre line beside every oncoming vehicle: traffic rule (no column; every
//               case the traffic rule decides is then unimportant, docs/synth.md rule 4)
enum class Counterfactual { kStraight, kSidewalk, kSolidLine };
// The label `row` would have had in that world: the rules' noise-free decision there where it
// differs from their noise-free decision here, else the label itself (its noise kept).
int counterfactual_label(const RuleLabel& row, Counterfactual world);

}  // namespace toi::data
