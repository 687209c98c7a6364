# Table 2 row 4: Zhang, Tawari, Martin, Crandall (ICRA 2020): interaction graph over the objects
# and a global node, 2 residual graph convolutions, RGB clip only (docs/baselines.md).
inherit: ../paper.yaml
name: table2_row4_zhang
model:
  kind: zhang
