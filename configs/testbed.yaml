# The synthetic testbed of the ablations (docs/training.md, "Testbed"): big enough that the
# guidance modules can see what their rules are about, small enough for Tables 3-5 with 3
# seeds in <= 3 hours on 2 cores. 128 x 128 inputs (the semantic map and V reach DISG as
# 4 x 4 maps instead of the tiny model's 2 x 2), 1/8-width backbones (C = 64), frozen (their
# maps are computed once per frame and cached on disk, shared by the rows of a seed), 4 x 4
# ROI pooling, C' = 32, T = 4; AdamW at 1e-3 (random weights move too little at the paper's
# SGD 1e-4 in a few epochs). Data: `toi synth --drives 16 --frames 150 --seed 1`, test drives
# 0012-0016 (data.split=drives).
inherit: paper.yaml
name: testbed
data:
  clip_length: 4
  split: drives
  test_drives: [ "0012", "0013", "0014", "0015", "0016" ]
model:
  input_size: 128
  backbone_width: 8
  roi_size: 4
  hidden: 32
  heads: 4
  oie_hidden: 16
prep:
  input_size: 128
train:
  epochs: 10
  optimizer: adamw
  lr: 0.001
  weight_decay: 0.05
  backbone_mode: frozen
  feature_cache: disk
