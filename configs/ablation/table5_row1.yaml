# Table 5 #1: no object-lane interaction, no weighting (= Table 3 #3)
inherit: ../paper.yaml
name: table5_row1
model:
  use_interaction: false
  use_weighting: false
