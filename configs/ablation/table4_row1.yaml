# Table 4 #1: no semantic feature, no intention mask (DISG absent; = Table 3 #2)
inherit: ../paper.yaml
name: table4_row1
model:
  use_disg: false
