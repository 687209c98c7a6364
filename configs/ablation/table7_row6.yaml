# Table 7: alpha = 0.01
inherit: ../paper.yaml
name: table7_row6
model:
  alpha: 0.01
