# Zhang (Table 2 row 4) image-free: interaction graph over box-trajectory nodes and a learned global node.
# Trained as configs/image_free/net.yaml, the image-free network (AdamW, 20 epochs, batch 32, one thread); docs/baselines.md "Table 2".
inherit: ../paper.yaml
name: zhang_boxes
model:
  kind: zhang
  image_free: true
train:
  optimizer: adamw
  lr: 0.001
  weight_decay: 0.01
  epochs: 20
  batch_size: 32
  eval_every: 0
  threads: 1
