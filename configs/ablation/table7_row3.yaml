# Table 7: a = 1, b = 1.5 (the paper's choice)
inherit: ../paper.yaml
name: table7_row3
model:
  mask_a: 1.0
  mask_b: 1.5
