# The paper's model (NeurIPS 2024, sections 4.2-4.5 and the appendix table; DESIGN.md "Model"):
# 320 x 320 inputs, T = 16, C = 512, C' = 256, W' = H' = 10; 176.6 M parameters.
# Every ablation in configs/ablation/ inherits this file and changes a few lines.
name: paper
data:
  clip_length: 16          # T
model:
  input_size: 320          # W = H
  backbone_width: 64       # torchvision ResNet18 (C = 512)
  roi_size: 10             # ROI pooling(10)
  roi_mode: max
  hidden: 256              # C'
  lstm_layers: 2           # LSTM(512 x 10 x 10, 256, 2)
  heads: 8                 # MHSA / MHCA (., 8)
  oie_hidden: 128          # MLP(256, {128, 2})
  lanes: 4                 # Linear(20 x 4, 256): 4 lanes x 10 points x (x, y)
  lane_points: 10
  use_spatial: true
  use_temporal: true
  use_disg: true
  use_semantics: true
  use_intention: true
  use_trg: true
  use_interaction: true
  use_weighting: true
  mask_a: 1.0
  mask_b: 1.5
  alpha: 0.001
  beta: 2.2                # deg/s
  gate: ste                # the hard gate of eq. 12 trained straight-through
  use_geometry: false      # beyond the paper
  image_free: false
  channels_last: true
  precision: fp32
