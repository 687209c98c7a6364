# Table 2 row 2: Ohn-Bar & Trivedi (PR 2017), visual + attribute model: ROI features of V over
# the clip, the last frame's scene context and the 28 box attributes (docs/baselines.md).
inherit: ../paper.yaml
name: table2_row2_ohnbar
model:
  kind: ohnbar_visual
  box_features: 28
  box_norm: zscore
