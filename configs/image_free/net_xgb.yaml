# The image-free network and the depth-6 trees together (a candidate of the nested selection,
# docs/training.md "Image-free model"): each trained by its own trainer on the same split, the
# score the mean of their probabilities, then each track's score smoothed over its own past
# (model.smooth 0.8 a frame: causal, so streaming gives the same scores).
inherit: ../paper.yaml
name: image_free_net_xgb
model:
  kind: ensemble
  members: [net.yaml, xgb.yaml]
  combine: mean
  smooth: 0.8
