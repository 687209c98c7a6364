#include "eval/report.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <sstream>

#include "core/error.h"
#include "core/text.h"
#include "eval/paper_tables.h"

namespace toi::eval {
namespace {

std::vector<std::string_view> split_commas(std::string_view line) {
  std::vector<std::string_view> out;
  size_t start = 0;
  while (true) {
    size_t comma = line.find(',', start);
    out.push_back(line.substr(start, comma == std::string_view::npos ? std::string_view::npos
                                                                        : comma - start));
    if (comma == std::string_view::npos) break;
    start = comma + 1;
  }
  return out;
}

std::string paper_figure(double v) {
  if (std::isnan(v)) return "-";
  char buf[32];
  std::snprintf(buf, sizeof buf, "%g", v);
  return buf;
}

std::vector<std::string> metric_cells(const std::string& name, const Metrics& m) {
  return {name,
          std::to_string(m.objects),
          std::to_string(m.positives),
          format_percent(m.ap),
          format_percent(m.f1),
          format_percent(m.accuracy),
          format_percent(m.precision),
          format_percent(m.recall)};
}

}  // namespace

std::string format_interval(const Interval& ci, int digits) {
  if (std::isnan(ci.lo) || std::isnan(ci.hi)) return "n/a";
  return "[" + format_percent(ci.lo, digits) + ", " + format_percent(ci.hi, digits) + "]";
}

std::vector<double> scores_of(const std::vector<ScoredObject>& objects) {
  std::vector<double> out;
  out.reserve(objects.size());
  for (const auto& o : objects) out.push_back(o.score);
  return out;
}

std::vector<int> labels_of(const std::vector<ScoredObject>& objects) {
  std::vector<int> out;
  out.reserve(objects.size());
  for (const auto& o : objects) out.push_back(o.label);
  return out;
}

Evaluation evaluate(const std::vector<ScoredObject>& objects, double threshold) {
  Evaluation e;
  e.threshold = threshold;
  std::vector<double> scores;
  std::vector<int> labels;
  std::map<std::string, std::pair<std::vector<double>, std::vector<int>>> by_drive;
  for (const auto& o : objects) {
    scores.push_back(o.score);
    labels.push_back(o.label);
    auto& d = by_drive[o.drive_id];
    d.first.push_back(o.score);
    d.second.push_back(o.label);
  }
  e.overall = compute_metrics(scores, labels, threshold);
  double sum = 0;
  for (const auto& [drive, sl] : by_drive) {
    e.per_drive.emplace_back(drive, compute_metrics(sl.first, sl.second, threshold));
    const double ap = e.per_drive.back().second.ap;
    if (!std::isnan(ap)) sum += ap, ++e.ap_drives;
  }
  if (e.ap_drives > 0) e.mean_drive_ap = sum / e.ap_drives;
  return e;
}

std::string mean_drive_ap_text(const Evaluation& evaluation) {
  std::string text = "mean per-drive AP " + format_percent(evaluation.mean_drive_ap);
  if (evaluation.mean_drive_ap_ci95.resamples > 0) text += " " + format_interval(evaluation.mean_drive_ap_ci95);
  return text + " over " + std::to_string(evaluation.ap_drives) + " drives";
}

std::string scores_csv(const std::vector<ScoredObject>& objects) {
  std::string out = "drive,frame,obj_id,label,score\n";
  char buf[64];
  for (const auto& o : objects) {
    std::snprintf(buf, sizeof buf, "%.9g", o.score);
    out += o.drive_id + "," + std::to_string(o.frame) + "," + std::to_string(o.obj_id) + "," +
           std::to_string(o.label) + "," + buf + "\n";
  }
  return out;
}

std::vector<ScoredObject> parse_scores_csv(const std::string& text, const std::string& origin) {
  std::vector<ScoredObject> out;
  const auto lines = split_lines(text);
  if (lines.empty() || lines[0].text != "drive,frame,obj_id,label,score")
    throw Error(origin, lines.empty() ? 0 : lines[0].number,
                "expected the header `drive,frame,obj_id,label,score`");
  for (size_t i = 1; i < lines.size(); ++i) {
    const auto& line = lines[i];
    const auto f = split_commas(line.text);
    if (f.size() != 5)
      throw Error(origin, line.number,
                  "expected 5 comma-separated fields, got " + std::to_string(f.size()));
    if (f[0].empty()) throw Error(origin, line.number, "empty drive id");
    ScoredObject o;
    o.drive_id = std::string(f[0]);
    o.frame = static_cast<int>(parse_int(f[1], origin, line.number, "frame"));
    o.obj_id = static_cast<int>(parse_int(f[2], origin, line.number, "obj_id"));
    o.label = static_cast<int>(parse_int(f[3], origin, line.number, "label"));
    if (o.label != 0 && o.label != 1)
      throw Error(origin, line.number, "label must be 0 or 1");
    o.score = parse_double(f[4], origin, line.number, "score");
    out.push_back(std::move(o));
  }
  return out;
}

std::string aligned_table(const std::vector<std::vector<std::string>>& rows) {
  if (rows.empty()) return "";
  size_t cols = 0;
  for (const auto& r : rows) cols = std::max(cols, r.size());
  std::vector<size_t> width(cols, 3);
  for (const auto& r : rows)
    for (size_t c = 0; c < r.size(); ++c) width[c] = std::max(width[c], r[c].size());
  std::string out;
  auto emit = [&](const std::vector<std::string>& r) {
    out += "|";
    for (size_t c = 0; c < cols; ++c) {
      const std::string cell = c < r.size() ? r[c] : "";
      // First column left-aligned (names), the rest right-aligned (figures).
      if (c == 0)
        out += " " + cell + std::string(width[c] - cell.size(), ' ') + " |";
      else
        out += " " + std::string(width[c] - cell.size(), ' ') + cell + " |";
    }
    out += "\n";
  };
  emit(rows[0]);
  out += "|";
  for (size_t c = 0; c < cols; ++c)
    out += (c == 0 ? ":" + std::string(width[c] + 1, '-') : std::string(width[c] + 1, '-') + ":") +
           "|";
  out += "\n";
  for (size_t i = 1; i < rows.size(); ++i) emit(rows[i]);
  return out;
}

std::string metrics_table(const Evaluation& evaluation) {
  std::vector<std::vector<std::string>> rows;
  rows.push_back({"drive", "objects", "important", "AP", "F1", "Acc", "P", "R"});
  for (const auto& [drive, m] : evaluation.per_drive) rows.push_back(metric_cells(drive, m));
  rows.push_back(metric_cells("overall", evaluation.overall));
  for (const auto& r : evaluation.per_rule) rows.push_back(metric_cells("rule:" + r.rule, r.metrics));
  return aligned_table(rows);
}

std::string markdown_report(const Evaluation& evaluation, const ReportInfo& info) {
  const auto& ours = paper_ours();
  const bool ohnbar = info.dataset == "ohnbar";
  const std::string column = ohnbar ? "Ohn-Bar" : "TOI";
  const auto& m = evaluation.overall;
  std::ostringstream md;
  md << "# Evaluation of `" << info.run << "`\n\n";
  md << "- config: `" << info.config_name << "`; model: " << info.model_summary << "\n";
  md << "- data: " << info.dataset << " annotations `" << info.annotations << "`; split `" << info.split << "` of a " << info.split_kind
     << " split; drives scored: ";
  for (size_t i = 0; i < info.drives.size(); ++i) md << (i ? ", " : "") << info.drives[i];
  md << "\n";
  md << "- objects: " << m.objects << " (" << m.positives << " important); threshold "
     << evaluation.threshold << "\n";
  md << "- AP " << format_percent(m.ap) << ", 95 % CI " << format_interval(evaluation.ap_ci95)
     << " (percentile bootstrap over the " << evaluation.per_drive.size() << " drives, "
     << evaluation.ap_ci95.resamples << " resamples); " << mean_drive_ap_text(evaluation) << "\n\n";

  md << "## Against the paper (Table 2, " << column << " columns)\n\n";
  std::vector<std::vector<std::string>> rows;
  rows.push_back({"method", "AP", "F1", "Acc"});
  rows.push_back({"this run", format_percent(m.ap), format_percent(m.f1),
                  format_percent(m.accuracy)});
  for (const auto& r : paper_table2()) {
    const std::string name = "paper: " + r.method;
    if (ohnbar)
      rows.push_back({name, paper_figure(r.ohnbar_ap), paper_figure(r.ohnbar_f1),
                      paper_figure(r.ohnbar_acc)});
    else
      rows.push_back(
          {name, paper_figure(r.toi_ap), paper_figure(r.toi_f1), paper_figure(r.toi_acc)});
  }
  md << aligned_table(rows) << "\n";
  md << "The paper's model on " << column << ": AP "
     << paper_figure(ohnbar ? ours.ohnbar_ap : ours.toi_ap) << " / F1 "
     << paper_figure(ohnbar ? ours.ohnbar_f1 : ours.toi_f1) << " / Acc "
     << paper_figure(ohnbar ? ours.ohnbar_acc : ours.toi_acc)
     << " (paper figures in percent; the paper uses its random frame split of TOI, "
        "8,121 : 1,737 frames, with ImageNet-pretrained backbones on an RTX 3090). "
        "Figures are comparable only for the same data and split.\n\n";

  md << "## Per drive\n\n" << metrics_table(evaluation) << "\n";
  if (!evaluation.per_rule.empty()) {
    md << "## Per rule of the synthetic world\n\n"
          "Each row: the important objects whose label that rule decided, against every unimportant "
          "object scored (so a rule's AP says how well its cases rank above all negatives); 95 % CI by "
          "drive bootstrap.\n\n";
    std::vector<std::vector<std::string>> rule_rows{{"rule", "important", "AP", "95 % CI", "F1", "Acc"}};
    for (const auto& r : evaluation.per_rule)
      rule_rows.push_back({r.rule, std::to_string(r.metrics.positives), format_percent(r.metrics.ap),
                           format_interval(r.ap_ci95), format_percent(r.metrics.f1), format_percent(r.metrics.accuracy)});
    md << aligned_table(rule_rows) << "\n";
  }
  md << "Confusion at " << evaluation.threshold << ": TP " << m.confusion.tp << ", FP "
     << m.confusion.fp << ", TN " << m.confusion.tn << ", FN " << m.confusion.fn << ".\n\n";
  if (!info.pr_curve_png.empty())
    md << "## Precision-recall curve\n\n![PR curve](" << info.pr_curve_png << ")\n\n";
  md << info.calibration;
  md << "## Notes\n\n"
        "- AP: area under the precision-recall curve with step interpolation (scikit-learn's "
        "`average_precision_score`): sum over distinct thresholds of (R_k - R_{k-1}) P_k; tied "
        "scores form one threshold.\n"
        "- F1 and Acc at the threshold above (important when score >= threshold).\n"
        "- `n/a`: undefined, e.g. AP of a drive without an important object.\n";
  if (!info.scores_csv.empty())
    md << "- Per-object scores: `" << info.scores_csv << "`.\n";
  return md.str();
}

}  // namespace toi::eval
