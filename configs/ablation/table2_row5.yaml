# Table 2 row 5: Li et al. (ICRA 2022): graph attention over the objects and an ego node (its
# velocity), ego action and trajectory of the next 10 frames (OXTS) as auxiliary supervision;
# no semi-supervised stage (docs/baselines.md).
inherit: ../paper.yaml
name: table2_row5_li
model:
  kind: li
