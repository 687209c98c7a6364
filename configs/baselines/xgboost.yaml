# Gradient-boosted trees (XGBoost C API: depth 3, 200 trees, learning rate 0.05, subsample 0.8)
# on the box feature set of logreg.yaml. The model is saved in RUN/model.json.
inherit: ../paper.yaml
name: xgboost
model:
  kind: xgboost
baseline:
  xgb_depth: 3
  xgb_trees: 200
  xgb_eta: 0.05
  xgb_subsample: 0.8
