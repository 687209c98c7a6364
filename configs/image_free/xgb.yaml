# Gradient-boosted trees on the 28 box features (a candidate of the nested selection,
# docs/training.md "Image-free model"): configs/baselines/xgboost.yaml with trees of depth 6
# (200 rounds, learning rate 0.05, row subsample 0.8).
inherit: ../baselines/xgboost.yaml
name: image_free_xgb
baseline:
  xgb_depth: 6
train:
  threads: 1
