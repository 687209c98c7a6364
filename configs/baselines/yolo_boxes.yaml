# YOLO-style box prior (Table 2 row 1): the last frame's box alone, MLP(6 -> 16 -> 2).
# Trained as configs/image_free/net.yaml, the image-free network (AdamW, 20 epochs, batch 32, one thread); docs/baselines.md "Table 2".
inherit: ../paper.yaml
name: yolo_boxes
model:
  kind: yolo
train:
  optimizer: adamw
  lr: 0.001
  weight_decay: 0.01
  epochs: 20
  batch_size: 32
  eval_every: 0
  threads: 1
