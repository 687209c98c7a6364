// The factory of the box-level baselines: one line per kind.
#include "baselines/box_model.h"

#include "baselines/heuristics.h"
#include "baselines/logistic.h"
#include "baselines/mlp.h"
#include "baselines/xgboost_model.h"
#include "core/error.h"

namespace toi::baselines {

std::vector<std::string> box_model_kinds() {
  return {"heuristic", "logreg", "mlp", "xgboost", "ohnbar"};
}

std::unique_ptr<BoxModel> make_box_model(const std::string& kind, const BaselineConfig& config) {
  check_config(config);
  if (kind == "heuristic") return std::make_unique<HeuristicModel>(config.heuristic);
  if (kind == "logreg") return make_logreg_model(config);
  if (kind == "mlp") return std::make_unique<MlpModel>(config);
  if (kind == "xgboost") return std::make_unique<XgboostModel>(config);
  if (kind == "ohnbar") return make_ohnbar_model(config);
  throw Error("baselines", 0,
              "unknown box model kind '" + kind +
                  "' (expected one of heuristic, logreg, mlp, xgboost, ohnbar)");
}

}  // namespace toi::baselines
