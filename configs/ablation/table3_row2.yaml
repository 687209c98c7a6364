# Table 3 #2: bottom-up + TRG
inherit: ../paper.yaml
name: table3_row2
model:
  use_disg: false
