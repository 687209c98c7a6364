# Table 3 #3: bottom-up + DISG
inherit: ../paper.yaml
name: table3_row3
model:
  use_trg: false
