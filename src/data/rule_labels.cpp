#include "data/rule_labels.h"

#include <algorithm>
#include <filesystem>
#include <tuple>

#include "core/error.h"
#include "core/text.h"

namespace toi::data {
namespace {

constexpr size_t kColumns = 8;
constexpr const char* kLayout = "frame obj_id label rule noise_flipped straight no_solid sidewalk";

int parse_bit(std::string_view field, const std::string& origin, long line, const char* what) {
  const long v = parse_int(field, origin, line, what);
  if (v != 0 && v != 1)
    throw Error(origin, line, std::string("expected ") + what + " 0 or 1, got '" + std::string(field) + "'");
  return static_cast<int>(v);
}

int parse_id(std::string_view field, const std::string& origin, long line, const char* what) {
  const long v = parse_int(field, origin, line, what);
  if (v < 0 || v > 1000000000L)
    throw Error(origin, line, std::string("expected a non-negative ") + what + ", got '" + std::string(field) + "'");
  return static_cast<int>(v);
}

}  // namespace

const std::vector<std::string>& rule_label_names() {
  static const std::vector<std::string> names{"bottom_up", "traffic_rule", "semantic_context",
                                              "static_roadside", "intention", "none"};
  return names;
}

std::string format_rule_labels(const std::vector<RuleLabel>& rows) {
  std::string out = std::string("# ") + kLayout + "\n";
  for (const auto& r : rows)
    out += std::to_string(r.frame) + " " + std::to_string(r.obj_id) + " " + std::to_string(r.label) + " " + r.rule +
           " " + (r.noise_flipped ? "1" : "0") + " " + std::to_string(r.straight) + " " +
           std::to_string(r.no_solid) + " " + std::to_string(r.sidewalk) + "\n";
  return out;
}

std::vector<RuleLabel> parse_rule_labels(std::string_view text, const std::string& origin) {
  std::vector<RuleLabel> rows;
  const auto& names = rule_label_names();
  for (const auto& line : split_lines(text)) {
    if (line.text.front() == '#') continue;  // the header (split_lines drops empty lines)
    const auto f = split_fields(line.text);
    if (f.size() != kColumns)
      throw Error(origin, line.number,
                  "expected " + std::to_string(kColumns) + " columns (" + kLayout + "), got " + std::to_string(f.size()));
    RuleLabel r;
    r.frame = parse_id(f[0], origin, line.number, "frame");
    r.obj_id = parse_id(f[1], origin, line.number, "obj_id");
    r.label = parse_bit(f[2], origin, line.number, "label");
    r.rule = std::string(f[3]);
    if (std::find(names.begin(), names.end(), r.rule) == names.end())
      throw Error(origin, line.number,
                  "unknown rule '" + r.rule + "' (expected bottom_up, traffic_rule, semantic_context, "
                  "static_roadside, intention or none)");
    r.noise_flipped = parse_bit(f[4], origin, line.number, "noise_flipped") == 1;
    r.straight = parse_bit(f[5], origin, line.number, "straight");
    r.no_solid = parse_bit(f[6], origin, line.number, "no_solid");
    r.sidewalk = parse_bit(f[7], origin, line.number, "sidewalk");
    if (!rows.empty() && std::tie(r.frame, r.obj_id) <= std::tie(rows.back().frame, rows.back().obj_id))
      throw Error(origin, line.number,
                  "expected rows sorted by (frame, obj_id), each once; got (" + std::to_string(r.frame) + ", " +
                      std::to_string(r.obj_id) + ") after (" + std::to_string(rows.back().frame) + ", " +
                      std::to_string(rows.back().obj_id) + ")");
    rows.push_back(std::move(r));
  }
  return rows;
}

RuleRows read_rule_rows(const std::string& path) {
  RuleRows rows;
  for (auto& r : parse_rule_labels(read_file(path), path)) {
    const auto key = std::make_pair(r.frame, r.obj_id);
    rows.emplace(key, std::move(r));
  }
  return rows;
}

std::string rules_dir_beside(const std::string& annotations_path) {
  namespace fs = std::filesystem;
  fs::path dir = fs::path(annotations_path).lexically_normal();
  if (dir.filename().empty()) dir = dir.parent_path();
  return (dir.parent_path() / "rules").string();
}

int counterfactual_label(const RuleLabel& row, Counterfactual world) {
  const int clean = row.label ^ static_cast<int>(row.noise_flipped);
  int there = clean;
  switch (world) {
    case Counterfactual::kStraight: there = row.straight; break;
    case Counterfactual::kSidewalk: there = row.sidewalk; break;
    case Counterfactual::kSolidLine: there = row.rule == "traffic_rule" ? 0 : clean; break;
  }
  return there != clean ? there : row.label;
}

}  // namespace toi::data
