# Table 5 #3: interaction + weighting (the full model)
inherit: ../paper.yaml
name: table5_row3
