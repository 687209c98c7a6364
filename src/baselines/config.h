#pragma once
// Config of the box-level baselines (src/baselines): hand features of an object's boxes scored
// by a heuristic, logistic regression, an MLP, XGBoost, or Ohn-Bar & Trivedi's attribute model.
// No LibTorch, no OpenCV.
#include <string>

#include "core/config_fields.h"

namespace toi::baselines {

struct BaselineConfig {
  std::string heuristic = "area";   // heuristic kind: area | area_centrality | bottom | corridor
  int motion_window = 5;            // frames back for the 12-feature motion terms
  bool cue_features = false;        // the "box" set gains path_ground, toward_path, turn_side
                                    // (features.h): 31 columns instead of 28
  double logreg_c = 1.0;            // L2 logistic regression: inverse regularisation strength C
                                    // (liblinear convention: loss sum * C + 0.5 ||w||^2)
  int mlp_hidden = 64;              // MLP: width of each hidden layer
  int mlp_layers = 2;               // MLP: hidden layers
  double mlp_lr = 1e-3;             // MLP: Adam learning rate
  double mlp_weight_decay = 1e-4;   // MLP: L2 weight decay (Adam, coupled, as torch.optim.Adam)
  int mlp_epochs = 300;             // MLP: passes over the training rows
  int mlp_batch = 256;              // MLP: rows per Adam step
  int xgb_depth = 3;                // XGBoost max_depth
  int xgb_trees = 200;              // XGBoost boosting rounds
  double xgb_eta = 0.05;            // XGBoost learning rate
  double xgb_subsample = 0.8;       // XGBoost row subsample
  double xgb_min_child_weight = 1.0;  // XGBoost min_child_weight (hessian sum a leaf needs)
  double xgb_colsample = 1.0;       // XGBoost colsample_bytree: share of features per tree
  bool xgb_monotone = false;        // XGBoost monotone_constraints on the box set: nearer / larger
                                    // / more central is never less important (xgboost_model.cpp)
  int ohnbar_window = 10;           // Ohn-Bar attributes: earlier frames of the track appended
                                    // (current values stand in where missing)
  int seed = 0;                     // seed of the stochastic learners (MLP init/order, XGBoost)
  int threads = 2;                  // XGBoost nthread

  template <class V>
  void visit(V& v) {
    v.choice("heuristic", heuristic, {"area", "area_centrality", "bottom", "corridor"}, "heuristic kind: box area, area x centrality, bottom y, share inside the ego corridor");
    v.field("motion_window", motion_window, "frames back for the motion features of the box set");
    v.field("cue_features", cue_features, "box set: add path_ground, toward_path, turn_side (31 columns, not 28)");
    v.field("logreg_c", logreg_c, "logistic regression: inverse L2 strength C (loss * C + 0.5 |w|^2)");
    v.field("mlp_hidden", mlp_hidden, "MLP: width of each hidden layer");
    v.field("mlp_layers", mlp_layers, "MLP: number of hidden ReLU layers");
    v.field("mlp_lr", mlp_lr, "MLP: Adam learning rate");
    v.field("mlp_weight_decay", mlp_weight_decay, "MLP: coupled L2 weight decay of Adam");
    v.field("mlp_epochs", mlp_epochs, "MLP: passes over the training rows");
    v.field("mlp_batch", mlp_batch, "MLP: rows per Adam step");
    v.field("xgb_depth", xgb_depth, "XGBoost: max_depth of each tree");
    v.field("xgb_trees", xgb_trees, "XGBoost: boosting rounds");
    v.field("xgb_eta", xgb_eta, "XGBoost: learning rate (eta)");
    v.field("xgb_subsample", xgb_subsample, "XGBoost: share of rows sampled per tree");
    v.field("xgb_min_child_weight", xgb_min_child_weight, "XGBoost: min_child_weight (hessian a leaf needs)");
    v.field("xgb_colsample", xgb_colsample, "XGBoost: colsample_bytree (share of features per tree)");
    v.field("xgb_monotone", xgb_monotone, "XGBoost: monotone constraints (taller, larger, lower, more central: never less important)");
    v.field("ohnbar_window", ohnbar_window, "Ohn-Bar attributes: earlier frames appended to the current ones");
    v.field("seed", seed, "seed of the MLP (init, batch order) and of XGBoost's subsampling");
    v.field("threads", threads, "XGBoost: threads (nthread)");
  }
};

// Throws toi::Error naming the first field out of its range (windows >= 0 / >= 1, C > 0, sizes
// >= 1, 0 < subsample <= 1, ...) and what was expected. make_box_model calls it.
void check_config(const BaselineConfig& config);

}  // namespace toi::baselines
