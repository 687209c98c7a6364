#pragma once
// Gradient-boosted trees through XGBoost's C API (libxgboost, Debian 1.7) on the raw
// (unstandardised) "box" features: objective binary:logistic, tree_method hist, xgb_trees
// rounds of depth xgb_depth, eta xgb_eta, row subsample xgb_subsample, seed, nthread threads.
// The booster is an opaque handle (freed RAII); save() embeds the model as XGBoost's own JSON
// text (XGBoosterSaveModelToBuffer, {"format": "json"}) and load() restores it, so a reloaded
// model scores bit-identically. Every failing XGBoost call becomes a toi::Error carrying
// XGBGetLastError().
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "baselines/box_model.h"

namespace toi::baselines {

class XgboostModel : public BoxModel {
 public:
  explicit XgboostModel(const BaselineConfig& config);
  std::string kind() const override { return "xgboost"; }
  std::string feature_set() const override { return "box"; }
  bool needs_fit() const override { return true; }
  void fit(const FeatureTable& train) override;
  std::vector<double> score(const FeatureTable& x) const override;
  // pred_contribs: [rows, cols + 1], each row summing to the margin logit(score).
  std::vector<float> margin_contributions(const FeatureTable& x) const override;
  // head + {"params": {...} (for reading), "model_json": XGBoost's JSON model, as text}
  nlohmann::json save() const override;
  void load(const nlohmann::json& state) override;

 private:
  // The booster's output for `x` under an XGBoosterPredictFromDMatrix config: [rows] (width 0)
  // or [rows, width], checked; `what` names it in errors.
  std::vector<float> predict(const FeatureTable& x, const char* predict_config, int64_t width, const char* what) const;
  struct BoosterFree {
    void operator()(void* booster) const;
  };
  BaselineConfig config_;
  std::vector<std::string> names_;
  std::unique_ptr<void, BoosterFree> booster_;
};

}  // namespace toi::baselines
