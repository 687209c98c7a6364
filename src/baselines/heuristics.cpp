// Heuristic baselines (heuristics.h): fixed functions of the "box" columns.
#include "baselines/heuristics.h"

#include <algorithm>
#include <cmath>
#include <utility>

#include "baselines/feature_detail.h"
#include "baselines/model_util.h"
#include "core/error.h"

namespace toi::baselines {
namespace {

// The corridor's edges: x_left(y) = kTopLeft - kSlope (y - kHorizon), x_right(y) = kTopRight +
// kSlope (y - kHorizon), for y in [kHorizon, 1]; kSlope = (0.47 - 0.25) / (1 - 0.45) = 0.4.
using detail::kHorizon;
constexpr double kTopLeft = 0.47, kTopRight = 0.53, kBottomLeft = 0.25;
constexpr double kSlope = (kTopLeft - kBottomLeft) / (1.0 - kHorizon);
constexpr double kTieArea = 1e-3;  // weight of the tie-breaking area term of "corridor"

double corridor_left(double y) { return kTopLeft - kSlope * (y - kHorizon); }
double corridor_right(double y) { return kTopRight + kSlope * (y - kHorizon); }

// Width of [x1, x2] inside the corridor at height y.
double overlap_width(double x1, double x2, double y) {
  return std::max(0.0, std::min(x2, corridor_right(y)) - std::max(x1, corridor_left(y)));
}

// The y in (ya, yb) where an edge of the corridor crosses x1 or x2: the overlap width is linear
// between consecutive ones (with ya and yb), so the trapezoid rule on them is exact.
std::vector<double> breakpoints(double x1, double x2, double ya, double yb) {
  std::vector<double> ys = {ya, yb};
  for (double c : {x1, x2})
    for (double y : {kHorizon + (kTopLeft - c) / kSlope, kHorizon + (c - kTopRight) / kSlope})
      if (y > ya && y < yb) ys.push_back(y);
  std::sort(ys.begin(), ys.end());
  return ys;
}

struct Heuristic {
  const char* name;
  double r_half;  // raw value scored 0.5
};
constexpr Heuristic kHeuristics[] = {
    {"area", 0.01}, {"area_centrality", 0.01}, {"bottom", 0.75}, {"corridor", 0.5}};

const Heuristic& find_heuristic(const std::string& name) {
  for (const Heuristic& h : kHeuristics)
    if (name == h.name) return h;
  throw Error(
      "baselines::heuristic", 0,
      "unknown heuristic '" + name + "' (expected one of area, area_centrality, bottom, corridor)");
}

int64_t column(const std::vector<std::string>& names, const std::string& name) {
  return std::find(names.begin(), names.end(), name) - names.begin();
}

}  // namespace

double corridor_share(double x1, double y1, double x2, double y2) {
  const double box_area = (x2 - x1) * (y2 - y1);
  if (!(box_area > 0)) return 0;
  const double ya = std::max(y1, kHorizon), yb = std::min(y2, 1.0);
  if (ya >= yb) return 0;
  const std::vector<double> ys = breakpoints(x1, x2, ya, yb);
  double inside = 0;
  for (size_t k = 1; k < ys.size(); ++k)
    inside += 0.5 * (ys[k] - ys[k - 1]) *
              (overlap_width(x1, x2, ys[k - 1]) + overlap_width(x1, x2, ys[k]));
  return std::clamp(inside / box_area, 0.0, 1.0);
}

std::vector<std::string> heuristic_names() {
  std::vector<std::string> names;
  for (const Heuristic& h : kHeuristics) names.emplace_back(h.name);
  return names;
}

HeuristicModel::HeuristicModel(std::string heuristic)
    : heuristic_(std::move(heuristic)), names_(feature_names("box", BaselineConfig{})) {
  find_heuristic(heuristic_);
  columns_ = {column(names_, "cx"),
              column(names_, "w"),
              column(names_, "h"),
              column(names_, "area"),
              column(names_, "center_offset"),
              column(names_, "bottom")};
}

void HeuristicModel::fit(const FeatureTable& train) {
  detail::check_columns(train, names_, kind());
}

double HeuristicModel::raw(const FeatureTable& x, int64_t row) const {
  const float* r = x.row(row);
  const double area = r[columns_.area];
  if (heuristic_ == "area") return area;
  if (heuristic_ == "area_centrality")
    return area * std::max(0.0, 1.0 - 2.0 * r[columns_.center_offset]);
  if (heuristic_ == "bottom") return r[columns_.bottom];
  // corridor: the box from its centre, size and bottom.
  const double x1 = r[columns_.cx] - 0.5 * r[columns_.w], x2 = r[columns_.cx] + 0.5 * r[columns_.w];
  const double y2 = r[columns_.bottom], y1 = y2 - r[columns_.h];
  return corridor_share(x1, y1, x2, y2) + kTieArea * area;
}

std::vector<double> HeuristicModel::score(const FeatureTable& x) const {
  detail::check_columns(x, names_, kind());
  const double r_half = find_heuristic(heuristic_).r_half;
  std::vector<double> scores(static_cast<size_t>(x.rows()));
  for (int64_t i = 0; i < x.rows(); ++i) {
    const double r = std::max(0.0, raw(x, i));
    scores[i] = r / (r + r_half);
  }
  return scores;
}

nlohmann::json HeuristicModel::save() const {
  nlohmann::json state = detail::state_head(kind(), feature_set(), names_);
  state["heuristic"] = heuristic_;
  return state;
}

void HeuristicModel::load(const nlohmann::json& state) {
  detail::read_state(state, kind(), names_, [&] {
    std::string heuristic = state.at("heuristic").get<std::string>();
    find_heuristic(heuristic);
    heuristic_ = std::move(heuristic);
  });
}

}  // namespace toi::baselines
