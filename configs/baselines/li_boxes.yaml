# Li (Table 2 row 5) image-free: graph attention over box-trajectory nodes and the ego node (speed, yaw rate); auxiliary ego action / trajectory loss from OXTS.
# Trained as configs/image_free/net.yaml, the image-free network (AdamW, 20 epochs, batch 32, one thread); docs/baselines.md "Table 2".
inherit: ../paper.yaml
name: li_boxes
model:
  kind: li
  image_free: true
train:
  optimizer: adamw
  lr: 0.001
  weight_decay: 0.01
  epochs: 20
  batch_size: 32
  eval_every: 0
  threads: 1
