# Table 7: alpha = 0.1
inherit: ../paper.yaml
name: table7_row5
model:
  alpha: 0.1
