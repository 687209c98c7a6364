# Table 7: a = 1, b = 1 (no emphasis)
inherit: ../paper.yaml
name: table7_row4
model:
  mask_a: 1.0
  mask_b: 1.0
