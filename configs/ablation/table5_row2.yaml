# Table 5 #2: object-lane interaction without weighting (p_c = 1)
inherit: ../paper.yaml
name: table5_row2
model:
  use_weighting: false
