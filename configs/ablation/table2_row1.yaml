# Table 2 row 1: YOLO-style prior: importance from the last frame's box alone (objectness /
# class prior of a detector), MLP(6 -> 16 -> 2); no images, no time, no ego (docs/baselines.md).
inherit: ../paper.yaml
name: table2_row1_yolo
model:
  kind: yolo
train:
  optimizer: adamw
  lr: 0.001
  weight_decay: 0.01
