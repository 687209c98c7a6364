# Table 4 #4: semantic feature + intention mask (the full model)
inherit: ../paper.yaml
name: table4_row4
