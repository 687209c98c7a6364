# Table 3 #4: bottom-up + TRG + DISG (the full model)
inherit: ../paper.yaml
name: table3_row4
