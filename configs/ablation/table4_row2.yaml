# Table 4 #2: semantic feature only (m = 1)
inherit: ../paper.yaml
name: table4_row2
model:
  use_intention: false
