# Table 3 #1: bottom-up only (no TRG, no DISG)
inherit: ../paper.yaml
name: table3_row1
model:
  use_trg: false
  use_disg: false
