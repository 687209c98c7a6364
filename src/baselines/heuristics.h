#pragma once
// Heuristic baselines: no training; each reads columns of the "box" table by name and squashes a
// raw value r >= 0 monotonically into [0, 1): score = r / (r + r_half), so that r = r_half
// scores 0.5 (negative r counts as 0). AP depends only on the order; r_half only places the
// 0.5 threshold of F1 / accuracy.
//   area             r = w * h                                        r_half = 0.01
//   area_centrality  r = area * max(0, 1 - 2 |cx - 0.5|)              r_half = 0.01
//   bottom           r = bottom y (nearer objects are lower on screen) r_half = 0.75
//   corridor         r = corridor_share(box) + 1e-3 * area            r_half = 0.5
//                    (the tiny area term breaks ties, e.g. among boxes wholly outside)
#include <string>
#include <vector>

#include "baselines/box_model.h"

namespace toi::baselines {

// The ego corridor, a fixed trapezoid in frame-relative units: bottom edge x in [0.25, 0.75] at
// y = 1, top edge x in [0.47, 0.53] at y = 0.45 (the horizon).
// The share of a frame-relative box's area inside it, exactly (piecewise-linear integration of
// the overlap width over y). 0 for a box of zero area.
double corridor_share(double x1, double y1, double x2, double y2);

std::vector<std::string> heuristic_names();  // area, area_centrality, bottom, corridor

class HeuristicModel : public BoxModel {
 public:
  // Throws toi::Error for a heuristic not in heuristic_names().
  explicit HeuristicModel(std::string heuristic);
  std::string kind() const override { return "heuristic"; }
  std::string feature_set() const override { return "box"; }
  bool needs_fit() const override { return false; }
  void fit(const FeatureTable& train) override;  // checks the columns; nothing to learn
  std::vector<double> score(const FeatureTable& x) const override;
  nlohmann::json save() const override;  // head + {"heuristic"}
  void load(const nlohmann::json& state) override;
  const std::string& heuristic() const { return heuristic_; }

 private:
  double raw(const FeatureTable& x, int64_t row) const;
  struct Columns {  // indices of the "box" columns read
    int64_t cx = 0, w = 0, h = 0, area = 0, center_offset = 0, bottom = 0;
  };
  std::string heuristic_;
  std::vector<std::string> names_;
  Columns columns_;
};

}  // namespace toi::baselines
