# Image-free geometry model (beyond the paper): no frames, no backbones. Objects are described by
# their box trajectory over T (position, size and their changes), refined by the Traffic Rule
# Guidance on the lanes, plus an embedding of the ego yaw rate E and its intention class.
# Trained from scratch, so AdamW instead of the paper's SGD (lr 1e-4 SGD leaves the scores at
# the base rate; SGD lr >= 1e-2 kills the ReLUs and collapses them to a constant). On the real
# TOI annotations, drives 0001 0013 0022 0028 held out: docs/training.md has the figures.
inherit: paper.yaml
name: boxes
model:
  image_free: true
  use_geometry: true
train:
  optimizer: adamw
  lr: 0.0003
  weight_decay: 0.05
  epochs: 40
