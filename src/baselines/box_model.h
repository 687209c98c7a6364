#pragma once
// The narrow surface every box-level baseline has (as scikit-learn's estimators: fit,
// predict_proba, get/set state), and the factory keyed by kind. A baseline scores each object
// from one row of a FeatureTable (features.h); a new baseline is one file + a line in
// make_box_model. No LibTorch, no OpenCV.
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "baselines/config.h"
#include "baselines/features.h"

namespace toi::baselines {

class BoxModel {
 public:
  virtual ~BoxModel() = default;
  virtual std::string kind() const = 0;         // "heuristic", "logreg", "mlp", "xgboost", "ohnbar"
  virtual std::string feature_set() const = 0;  // which FeatureTable it reads ("box" or "ohnbar")
  virtual bool needs_fit() const = 0;           // false for heuristics
  // Throws toi::Error on an empty table, a wrong column count (or other column names), a
  // single-class table where it cannot learn.
  virtual void fit(const FeatureTable& train) = 0;
  // [rows] in [0, 1]; throws toi::Error if not fitted / wrong columns.
  virtual std::vector<double> score(const FeatureTable& x) const = 0;
  // Exact per-feature contributions to the log-odds margin, [rows, cols + 1] row-major with the
  // bias last, where the learner has them (XGBoost's TreeSHAP); empty for the others (reasons
  // then come from baselines/cues.h's cue_shapley).
  virtual std::vector<float> margin_contributions(const FeatureTable& x) const {
    (void)x;
    return {};
  }
  // Everything needed to score again: {"kind", "feature_set", "feature_names", ...}.
  virtual nlohmann::json save() const = 0;
  // Throws toi::Error on a state of another kind, other feature names or a malformed state.
  virtual void load(const nlohmann::json& state) = 0;
};

// kind: heuristic | logreg | mlp | xgboost | ohnbar (config.heuristic picks the heuristic).
// Throws toi::Error naming the kind and the valid kinds, or a config field out of range.
std::unique_ptr<BoxModel> make_box_model(const std::string& kind, const BaselineConfig& config);
std::vector<std::string> box_model_kinds();

}  // namespace toi::baselines
