#pragma once
// L2-regularised logistic regression with an unregularised intercept, on scaled features:
//   minimise  C * sum_i [log(1 + exp(s_i)) - y_i s_i] + 0.5 ||w||^2,  s_i = w . z_i + b,
// (liblinear's convention for C), z = the row scaled by the training data. Fitted by Newton's
// method (IRLS) with a backtracking line search, to max |gradient| < 1e-8 or 100 iterations;
// deterministic. Two kinds share it:
//   logreg   the "box" set, standardised (training mean / population std; std 0 -> 1)
//   ohnbar   the "ohnbar" set, each column min-max scaled to [0, 1] on the training data (as
//            Ohn-Bar & Trivedi's code; test rows are not clipped), C = config.logreg_c
#include <memory>
#include <string>
#include <vector>

#include "baselines/box_model.h"
#include "baselines/model_util.h"

namespace toi::baselines {

class LogisticModel : public BoxModel {
 public:
  enum class Scaling { kStandard, kMinMax };
  LogisticModel(std::string kind, std::string feature_set, Scaling scaling,
                const BaselineConfig& config);
  std::string kind() const override { return kind_; }
  std::string feature_set() const override { return feature_set_; }
  bool needs_fit() const override { return true; }
  void fit(const FeatureTable& train) override;
  std::vector<double> score(const FeatureTable& x) const override;
  // head + {"scaling", "scaler": {"offset", "inv_scale"}, "weights", "intercept", "c",
  // "iterations"}
  nlohmann::json save() const override;
  void load(const nlohmann::json& state) override;

  const std::vector<double>& weights() const { return weights_; }  // [cols], scaled space
  double intercept() const { return intercept_; }
  int iterations() const { return iterations_; }  // Newton steps of the last fit

 private:
  std::string kind_, feature_set_;
  Scaling scaling_;
  double c_;
  std::vector<std::string> names_;
  detail::Scaler scaler_;
  std::vector<double> weights_;
  double intercept_ = 0;
  int iterations_ = 0;
  bool fitted_ = false;
};

std::unique_ptr<BoxModel> make_logreg_model(const BaselineConfig& config);
std::unique_ptr<BoxModel> make_ohnbar_model(const BaselineConfig& config);  // ohnbar.cpp

}  // namespace toi::baselines
