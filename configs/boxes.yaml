# The image-free model (no frames, no backbones): what nested by-drive cross-validation over the
# 14 shared TOI drives ranks first among eight candidates (docs/training.md "Image-free model").
# Two members, each trained by its own trainer on the same split:
#   image_free/net.yaml  the image-free network on the 28 hand box features (5-head ensemble)
#   image_free/xgb.yaml  gradient-boosted trees (XGBoost, depth 6) on the same features
# combined by rank mean (each score's rank among its member's own training scores, averaged and
# mapped back to the probability scale), then each track's score smoothed over its own past
# (weight 0.8 a frame; causal, so `toi predict` streams it as `toi eval` scores it).
inherit: paper.yaml
name: boxes
model:
  kind: ensemble
  members: [image_free/net.yaml, image_free/xgb.yaml]
  combine: rank_mean
  smooth: 0.8
