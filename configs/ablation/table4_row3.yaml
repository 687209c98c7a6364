# Table 4 #3: intention mask only (no G: the mask weights the last frame's V map)
inherit: ../paper.yaml
name: table4_row3
model:
  use_semantics: false
