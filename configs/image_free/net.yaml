# Image-free network (a candidate of the nested selection, docs/training.md "Image-free model"):
# no frames, no backbones. Each object is described by the 28 hand features of src/baselines'
# "box" set (geometry now, motion over the clip, track age, context among the frame's objects,
# ego yaw rate), z-scored with the training objects' statistics, through a 5-member ensemble of
# (Linear(28, 64) + ReLU + Dropout 0.5 + Linear(64, 64) + LN + ReLU, OIE 64 -> 32 -> 2) heads,
# each trained on its own BCE + focal loss; the score is the mean of the members' probabilities.
# Trained from scratch, so AdamW. One thread: the products are tiny, and a second thread only
# adds synchronisation.
inherit: ../paper.yaml
name: image_free_net
model:
  image_free: true
  use_geometry: false
  use_trg: false
  hidden: 64
  oie_hidden: 32
  box_features: 28
  box_norm: zscore
  box_dropout: 0.5
  box_ensemble: 5
train:
  optimizer: adamw
  lr: 0.001
  weight_decay: 0.01
  epochs: 20
  batch_size: 32
  eval_every: 0
  threads: 1
