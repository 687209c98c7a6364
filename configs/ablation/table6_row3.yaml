# Table 6 #3: spatial + temporal (the full model)
inherit: ../paper.yaml
name: table6_row3
