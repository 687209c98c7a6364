#pragma once
// Reasons: which cue of an object's boxes made a model score it important (docs/reasons.md).
// The 28 "box" features (features.h), and the 3 of baseline.cue_features, fall into seven named
// cue groups:
//   distance  how near it is: w, h, area, cy, bottom, aspect and the ranks / shares of size and
//             height among the frame's objects (rank_height, rank_bottom, is_tallest, rank_area,
//             is_largest, height_rel, area_rel)
//   path      where it is against the ego path: cx, center_offset, rank_center (path_ground)
//   closing   how fast it comes nearer: dh, dbottom, dh_clip, dbottom_clip
//   lateral   its sideways motion (towards or away from the path): dcx, dcx_clip (toward_path)
//   turn      the ego turning (towards it or not): ego_yaw (turn_side), and a network's
//             yaw-rate input E
//   age       how long it has been tracked: age, has_past, has_past_clip
//   scene     the crowd around it: log_objects, nearest
// An attribution gives each group a contribution on the log-odds scale, logit(score), with
//   bias + sum of the contributions = logit(score)   (exactly; tests/baselines/cues_test.cpp)
// from one of two methods:
//   tree_shap    XGBoost's own per-feature contributions (pred_contribs, TreeSHAP), summed per
//                group; bias = the trees' expected margin;
//   cue_shapley  the exact Shapley values of the seven groups for any model that scores rows
//                of these features: a group left out takes its value in the reference row (the
//                training objects' mean, and their mean yaw rate for `turn`); all 2^7 = 128
//                coalitions of every row are scored in one call; bias = logit(score of the
//                reference).
// The reason of an object is the group with the largest positive contribution (none when no
// group raises its score above the reference). Standard library only.
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "baselines/features.h"

namespace toi::baselines {

// distance, path, closing, lateral, turn, age, scene (in this order).
const std::vector<std::string>& cue_names();
constexpr int kTurnCue = 4;  // index of "turn" (the group the yaw-rate input belongs to)

// The cue group (index into cue_names) of each column. Throws toi::Error naming a column of no
// group.
std::vector<int> cues_of_columns(const std::vector<std::string>& feature_names);

struct CueAttribution {
  std::vector<double> cues;  // [cue_names().size()] log-odds contributions
  double bias = 0;           // log-odds of the reference (tree_shap: the expected margin)
  double total() const;      // bias + sum(cues) = logit(score)
};

// The name of the group with the largest positive contribution, or "" when none is positive.
std::string top_cue(const CueAttribution& attribution);

// log(p / (1 - p)) with p clamped to [1e-7, 1 - 1e-7].
double logit(double p);

// Scores rows of "box" features; yaw_rate_deg_s[i] is row i's clip yaw rate E (deg/s).
using RowScorer =
    std::function<std::vector<double>(const FeatureTable& rows, const std::vector<double>& yaw_rate_deg_s)>;

// The reference an absent group takes its value from.
struct CueReference {
  std::vector<std::string> feature_names;
  std::vector<double> means;     // [cols] training objects' mean of each column
  double yaw_rate_deg_s = 0;     // their mean yaw rate
  int64_t objects = 0;           // how many objects the means are over
};
// The mean of every column of `table` and of `yaw_rate_deg_s` (one per row). Throws on an
// empty table or a yaw rate count other than its rows.
CueReference cue_reference(const FeatureTable& table, const std::vector<double>& yaw_rate_deg_s);

// Exact group Shapley values (cue_shapley above) of every row of `rows`, scored by `score`.
// Rows are scored `chunk` at a time (x 128 coalitions per call). Throws when the reference's
// names differ from the rows'.
std::vector<CueAttribution> cue_shapley(const FeatureTable& rows, const std::vector<double>& yaw_rate_deg_s,
                                        const CueReference& reference, const RowScorer& score,
                                        int64_t chunk = 256);

// Per-feature contributions [rows, cols + 1] (row-major, the last column the bias, as XGBoost's
// pred_contribs) summed into groups (tree_shap above).
std::vector<CueAttribution> grouped_contributions(const std::vector<float>& contributions, int64_t rows,
                                                  const std::vector<std::string>& feature_names);

}  // namespace toi::baselines
