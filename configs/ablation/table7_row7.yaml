# Table 7: alpha = 0.001 (the paper's choice)
inherit: ../paper.yaml
name: table7_row7
model:
  alpha: 0.001
