#pragma once
// Reasons checked against the synthetic world's rules (docs/reasons.md). For each object that is
// important (label 1) and whose label a rule decided (annotations/rules/, docs/synth.md), is the
// reason the model gives (its top cue) one the rule corresponds to? The mapping follows the
// rules' own text:
//   rule (docs/synth.md)  what decides it                                  box cues   guidance
//   bottom_up             a vehicle near ahead in the ego lane, closing    distance,  bottom_up
//                         fast, or cutting in                              closing,
//                                                                          lateral
//   semantic_context      a person or cyclist on the carriageway, not on   path       semantic
//                         the sidewalk
//   traffic_rule          an oncoming vehicle with no solid line between   path       traffic_rule
//   intention             a crossing vehicle on the side the ego turns to  turn       intention
//   static_roadside       a parked vehicle pulling out into the ego lane   lateral    bottom_up
// "box cues" are baselines/cues.h's groups (models of the box features); "guidance" the paper
// network's factors (the guidance switched off that lowers the score most).
//
// Chance, two ways: overall, the agreement of the best constant answer (the share of the most
// common expected reason); per rule, the agreement if the reasons given were independent of the
// rule (the share of all reasons given that the rule accepts). Intervals: drive bootstrap.
// Standard library only.
#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "eval/bootstrap.h"
#include "eval/metrics.h"

namespace toi::eval {

// One explained object: its drive, ground truth, score, rule ("" or "none" when unknown) and reason
// ("" when the model gives none).
struct ReasonedObject {
  std::string drive_id;
  int label = 0;
  double score = 0;
  std::string rule;
  std::string reason;
};

enum class ReasonKind { kBoxCues, kGuidance };

// Rule -> the reasons it accepts, in the order of the table above.
const std::vector<std::pair<std::string, std::vector<std::string>>>& rule_reasons(ReasonKind kind);

struct ReasonAgreement {
  std::string rule;                  // "overall" for the pooled row
  std::vector<std::string> accepted;  // the reasons the rule accepts (overall: empty)
  int64_t objects = 0;               // important objects of the rule checked
  double agreement = 0;              // share whose reason the rule accepts (NaN without objects)
  Interval ci95{0, 0, 0};            // drive bootstrap of the agreement
  double chance = 0;                 // see above
  double found = 0;                  // share of them the model scores important (score >= the
                                     // threshold): a reason can name a cue only for a score the
                                     // model gives (NaN without objects)
};

struct ReasonReport {
  std::vector<ReasonAgreement> per_rule;  // rules with at least one checked object
  ReasonAgreement overall;
  std::string best_constant;              // the reason behind overall.chance
  std::vector<std::pair<std::string, int64_t>> important_reasons;  // reasons of objects scored
                                                                   // important (score >= threshold),
                                                                   // most common first ("" as "none")
  int64_t scored_important = 0;
  int drives = 0;                         // drives with checked objects
};

ReasonReport reason_report(const std::vector<ReasonedObject>& objects, ReasonKind kind, double threshold,
                           const BootstrapOptions& options);

// Markdown: the agreement table (rule, objects, found, agreement, 95 % CI, chance) and the
// reasons of the objects scored important.
std::string reasons_markdown(const ReasonReport& report, const std::string& method);

}  // namespace toi::eval
