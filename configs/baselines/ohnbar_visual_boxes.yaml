# Ohn-Bar visual model (Table 2 row 2) image-free: its attribute half alone (the 28 box attributes through the shared encoder).
# Trained as configs/image_free/net.yaml, the image-free network (AdamW, 20 epochs, batch 32, one thread); docs/baselines.md "Table 2".
inherit: ../paper.yaml
name: ohnbar_visual_boxes
model:
  kind: ohnbar_visual
  image_free: true
  box_features: 28
  box_norm: zscore
train:
  optimizer: adamw
  lr: 0.001
  weight_decay: 0.01
  epochs: 20
  batch_size: 32
  eval_every: 0
  threads: 1
