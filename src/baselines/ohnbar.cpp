// Ohn-Bar & Trivedi's attribute model (ICPR 2016 / PR 2017, /work/shared/BASELINES.md section
// 1): L2 logistic regression (liblinear -s 0) on the "ohnbar" attributes, each column min-max
// scaled to [0, 1] on the training data, C = config.logreg_c. "Important" = the positive class.
// Their liblinear also regularises the bias (-B 1); here the intercept is free, as for logreg.
#include "baselines/logistic.h"

namespace toi::baselines {

std::unique_ptr<BoxModel> make_ohnbar_model(const BaselineConfig& config) {
  return std::make_unique<LogisticModel>("ohnbar", "ohnbar", LogisticModel::Scaling::kMinMax,
                                         config);
}

}  // namespace toi::baselines
