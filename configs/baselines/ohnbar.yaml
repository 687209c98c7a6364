# Ohn-Bar & Trivedi's attribute model (Pattern Recognition 2017; their MATLAB code): L2 logistic
# regression on per-object attributes over a window of earlier frames with their DCT, each column
# min-max scaled on the training data. The 3D attributes (KITTI tracklets) are replaced by
# image-plane stand-ins: src/baselines/features.h, docs/baselines.md.
inherit: ../paper.yaml
name: ohnbar_attributes
model:
  kind: ohnbar
baseline:
  ohnbar_window: 10
  logreg_c: 1.0
