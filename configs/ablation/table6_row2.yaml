# Table 6 #2: object temporal feature only
inherit: ../paper.yaml
name: table6_row2
model:
  use_spatial: false
