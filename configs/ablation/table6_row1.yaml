# Table 6 #1: object spatial feature only
inherit: ../paper.yaml
name: table6_row1
model:
  use_temporal: false
