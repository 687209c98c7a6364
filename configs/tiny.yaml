# A tiny model built from the same code, for tests and the demo: 64 x 64 inputs, 1/8-width
# backbones (C = 64), 4 x 4 ROI pooling, C' = 32, T = 4.
inherit: paper.yaml
name: tiny
data:
  clip_length: 4
model:
  input_size: 64
  backbone_width: 8
  roi_size: 4
  hidden: 32
  heads: 4
  oie_hidden: 16
prep:
  input_size: 64           # prepared inputs at the model's input size
