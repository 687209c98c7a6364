# Table 7: a = 1, b = 2
inherit: ../paper.yaml
name: table7_row2
model:
  mask_a: 1.0
  mask_b: 2.0
