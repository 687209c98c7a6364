# L2 logistic regression on the documented box feature set (src/baselines/features.h: geometry,
# motion over the clip, track age, context among the frame's objects, ego yaw rate), standardised
# features, fitted by Newton's method. docs/baselines.md has its cross-validated figures.
inherit: ../paper.yaml
name: logreg
model:
  kind: logreg
baseline:
  logreg_c: 1.0
