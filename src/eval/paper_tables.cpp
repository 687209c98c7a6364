#include "eval/paper_tables.h"

#include <cmath>
#include <cstdio>
#include <limits>

#include "core/error.h"
#include "eval/report.h"

namespace toi::eval {
namespace {

constexpr double kNone = std::numeric_limits<double>::quiet_NaN();

std::string figure(double v) {
  if (std::isnan(v)) return "-";
  char buf[32];
  std::snprintf(buf, sizeof buf, "%g", v);
  return buf;
}

std::vector<PaperAblationTable> make_ablation_tables() {
  std::vector<PaperAblationTable> t;
  t.push_back({3,
               "Ablation study on top-down and bottom-up framework",
               {"BU", "TRG", "DISG"},
               {{"#1", {true, false, false}, 20, 25},
                {"#2", {true, true, false}, 31, 35},
                {"#3", {true, false, true}, 52, 39},
                {"#4", {true, true, true}, 60, 54}}});
  t.push_back({4,
               "Ablation study on DISG",
               {"Seman.", "Intent."},
               {{"#1", {false, false}, 31, 35},
                {"#2", {true, false}, 49, 48},
                {"#3", {false, true}, 35, 39},
                {"#4", {true, true}, 60, 54}}});
  t.push_back({5,
               "Ablation study on TRG",
               {"Interac.", "Weight."},
               {{"#1", {false, false}, 52, 39},
                {"#2", {true, false}, 46, 45},
                {"#3", {true, true}, 60, 54}}});
  t.push_back({6,
               "Ablation study on OFE",
               {"Spat.", "Temp."},
               {{"#1", {true, false}, 34, 35},
                {"#2", {false, true}, 14, 15},
                {"#3", {true, true}, 60, 54}}});
  t.push_back({7,
               "Ablation studies on hyperparameter selection",
               {},
               {{"a = 1, b = 2.5", {}, 51, 41},
                {"a = 1, b = 2", {}, 56, 51},
                {"a = 1, b = 1.5", {}, 60, 54},
                {"a = 1, b = 1", {}, 49, 48},
                {"alpha = 0.1", {}, 57, 45},
                {"alpha = 0.01", {}, 55, 52},
                {"alpha = 0.001", {}, 60, 54}}});
  return t;
}

}  // namespace

const std::vector<PaperComparisonRow>& paper_table2() {
  static const std::vector<PaperComparisonRow> rows = {
      {"Yolo", 5, 9, 14, 25, 48, 34, 278},
      {"Ohn-Bar (PR'2017)", 19, 28, 74, 39, 14, 62, 100},
      {"Goal (ICRA'2019)", 50, 49, 90, 52, 26, 65, 155},
      {"Zhang (ICRA'2020)", 16, 0, 91, 28, 10, 54, 200},
      {"Li (ICRA'2022)", 23, 0, 91, 41, 0, 64, 202},
      {"MENet (CVPR'2023)", kNone, 26, 76, kNone, 12, 62, 122},
      {"A2S (CVPR'2023)", kNone, 9, 78, kNone, 18, 61, 120},
      {"PGNet (CVPR'2022)", kNone, 30, 84, kNone, 27, 55, 130},
      {"Ours (paper)", 60, 54, 92, 64, 53, 69, 115},
  };
  return rows;
}

const PaperComparisonRow& paper_ours() { return paper_table2().back(); }

const PaperAblationTable& paper_ablation_table(int number) {
  static const std::vector<PaperAblationTable> tables = make_ablation_tables();
  for (const auto& t : tables)
    if (t.number == number) return t;
  throw Error("paper tables", 0,
              "no ablation table " + std::to_string(number) + " (expected 3, 4, 5, 6 or 7)");
}

std::string format_ablation_table(const PaperAblationTable& table,
                                  const std::vector<std::optional<Metrics>>& ours) {
  if (ours.size() != table.rows.size())
    throw Error("paper tables", 0,
                "table " + std::to_string(table.number) + " has " +
                    std::to_string(table.rows.size()) + " rows, got " +
                    std::to_string(ours.size()) + " results");
  std::vector<std::vector<std::string>> rows;
  std::vector<std::string> header = {table.number == 7 ? "Parameter" : "Method"};
  for (const auto& c : table.columns) header.push_back(c);
  for (const char* h : {"paper AP", "paper F1", "our AP", "our F1", "our Acc", "objects"})
    header.push_back(h);
  rows.push_back(header);
  for (size_t i = 0; i < table.rows.size(); ++i) {
    const auto& r = table.rows[i];
    std::vector<std::string> cells = {r.label};
    for (bool mark : r.marks) cells.push_back(mark ? "x" : "");
    cells.push_back(figure(r.ap));
    cells.push_back(figure(r.f1));
    if (ours[i]) {
      cells.push_back(format_percent(ours[i]->ap));
      cells.push_back(format_percent(ours[i]->f1));
      cells.push_back(format_percent(ours[i]->accuracy));
      cells.push_back(std::to_string(ours[i]->objects));
    } else {
      for (int k = 0; k < 4; ++k) cells.push_back("-");
    }
    rows.push_back(cells);
  }
  return "Table " + std::to_string(table.number) + ": " + table.caption + " (figures in %)\n\n" +
         aligned_table(rows);
}

}  // namespace toi::eval
