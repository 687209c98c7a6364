# Table 2 row 8: the paper's network ("Ours"), as configs/paper.yaml.
inherit: ../paper.yaml
name: table2_row8_ours
