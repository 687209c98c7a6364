# Table 7: a = 1, b = 2.5
inherit: ../paper.yaml
name: table7_row1
model:
  mask_a: 1.0
  mask_b: 2.5
