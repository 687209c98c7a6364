#include "baselines/config.h"

#include <string>

#include "core/error.h"

namespace toi::baselines {
namespace {

void require(bool ok, const std::string& field, const std::string& value,
             const std::string& expected) {
  if (!ok)
    throw Error("baselines config", 0,
                "baselines." + field + " = " + value + " (expected " + expected + ")");
}

void require_at_least(int value, int least, const std::string& field) {
  require(value >= least, field, std::to_string(value), ">= " + std::to_string(least));
}

void require_positive(double value, const std::string& field) {
  require(value > 0, field, std::to_string(value), "> 0");
}

}  // namespace

void check_config(const BaselineConfig& config) {
  require(config.heuristic == "area" || config.heuristic == "area_centrality" ||
              config.heuristic == "bottom" || config.heuristic == "corridor",
          "heuristic", "'" + config.heuristic + "'",
          "one of area, area_centrality, bottom, corridor");
  require_at_least(config.motion_window, 1, "motion_window");
  require_positive(config.logreg_c, "logreg_c");
  require_at_least(config.mlp_hidden, 1, "mlp_hidden");
  require_at_least(config.mlp_layers, 0, "mlp_layers");
  require_positive(config.mlp_lr, "mlp_lr");
  require(config.mlp_weight_decay >= 0, "mlp_weight_decay", std::to_string(config.mlp_weight_decay),
          ">= 0");
  require_at_least(config.mlp_epochs, 1, "mlp_epochs");
  require_at_least(config.mlp_batch, 1, "mlp_batch");
  require_at_least(config.xgb_depth, 1, "xgb_depth");
  require_at_least(config.xgb_trees, 1, "xgb_trees");
  require_positive(config.xgb_eta, "xgb_eta");
  require(config.xgb_subsample > 0 && config.xgb_subsample <= 1, "xgb_subsample",
          std::to_string(config.xgb_subsample), "in (0, 1]");
  require(config.xgb_min_child_weight >= 0, "xgb_min_child_weight", std::to_string(config.xgb_min_child_weight), ">= 0");
  require(config.xgb_colsample > 0 && config.xgb_colsample <= 1, "xgb_colsample",
          std::to_string(config.xgb_colsample), "in (0, 1]");
  require_at_least(config.ohnbar_window, 0, "ohnbar_window");
  require_at_least(config.threads, 1, "threads");
}

}  // namespace toi::baselines
