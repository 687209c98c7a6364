#pragma once
// Scoring a set of objects per drive and overall, the per-object scores CSV, and the texts that
// present a result: a terminal table and a Markdown report beside the paper's Table 2.
// Standard library only.
#include <cmath>
#include <string>
#include <utility>
#include <vector>

#include "eval/metrics.h"

namespace toi::eval {

// One scored object: the model's importance probability for object `obj_id` of the clip that
// ends at `frame` of drive `drive_id`.
struct ScoredObject {
  std::string drive_id;
  int frame = 0;
  int obj_id = 0;
  int label = 0;       // ground truth, 1 = important
  double score = 0;    // predicted probability in [0, 1]
};

// The metrics of one rule group of a synthetic set (eval/per_rule.h): the important objects whose
// label that rule decided, against every unimportant object scored.
struct RuleMetrics {
  std::string rule;
  Metrics metrics;
  Interval ap_ci95{std::nan(""), std::nan(""), 0};  // drive bootstrap, as Evaluation::ap_ci95
};

struct Evaluation {
  double threshold = 0.5;
  Metrics overall;                                         // every object pooled
  Interval ap_ci95{std::nan(""), std::nan(""), 0};         // drive-bootstrap 95 % CI of
                                                           // overall.ap (eval/bootstrap.h)
  std::vector<std::pair<std::string, Metrics>> per_drive;  // sorted by drive id
  std::vector<RuleMetrics> per_rule;                       // synthetic sets with rule side files
  // The mean of the per-drive APs over the drives with an important object (pooled AP is
  // dominated by the drive with the most of them; this weighs every drive alike), with its
  // drive-bootstrap 95 % CI (resampling those drives).
  double mean_drive_ap = std::nan("");
  int ap_drives = 0;                                       // drives it is the mean over
  Interval mean_drive_ap_ci95{std::nan(""), std::nan(""), 0};
};

// "mean per-drive AP 52.1 [40.2, 63.0] over 12 drives" (the interval when it was computed).
std::string mean_drive_ap_text(const Evaluation& evaluation);

// "[lo, hi]" in percent, or "n/a".
std::string format_interval(const Interval& ci, int digits = 1);

// Each object's score / label, in order.
std::vector<double> scores_of(const std::vector<ScoredObject>& objects);
std::vector<int> labels_of(const std::vector<ScoredObject>& objects);

// Metrics over all objects pooled, and over each drive's objects.
Evaluation evaluate(const std::vector<ScoredObject>& objects, double threshold);

// CSV with header `drive,frame,obj_id,label,score` (score with 9 significant digits).
std::string scores_csv(const std::vector<ScoredObject>& objects);
// Reads what scores_csv wrote; throws toi::Error(origin, line, ...) on a malformed row.
std::vector<ScoredObject> parse_scores_csv(const std::string& text, const std::string& origin);

// A Markdown table with aligned columns; rows[0] is the header.
std::string aligned_table(const std::vector<std::vector<std::string>>& rows);

// A fixed-width table: one line per drive, then `overall` (AP, F1, Acc, P, R in percent), then
// one `rule:NAME` line per rule group when there are any.
std::string metrics_table(const Evaluation& evaluation);

// What the Markdown report says about where the result came from.
struct ReportInfo {
  std::string run;            // run folder
  std::string config_name;    // ExperimentConfig::name
  std::string dataset;        // toi | ohnbar (annotation format: which column of Table 2 applies)
  std::string annotations;    // annotation folder scored
  std::string split;          // train | test | all
  std::string split_kind;     // frames | drives
  std::vector<std::string> drives;  // drives scored
  std::string model_summary;  // e.g. "image_free, geometry stream" or "paper model"
  std::string pr_curve_png;   // file name relative to the report (empty: none)
  std::string scores_csv;     // file name relative to the report
  std::string calibration;    // the "Calibration" section (eval/score_calibration.h:
                              // calibration_markdown), after the PR curve; empty: none
};

// Markdown: the result beside the paper's Table 2 (TOI: AP 60 / F1 54 / Acc 92; Ohn-Bar: 64 /
// 53 / 69), then the per-drive table, the confusion counts and the undefined-metric conventions.
std::string markdown_report(const Evaluation& evaluation, const ReportInfo& info);

}  // namespace toi::eval
