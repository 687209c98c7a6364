# Goal (Table 2 row 3) image-free: box trajectory (GeometryEncoder) + the ego goal (speed and yaw rate now and over the next model.future_frames frames; zeros where the drives have no OXTS).
# Trained as configs/image_free/net.yaml, the image-free network (AdamW, 20 epochs, batch 32, one thread); docs/baselines.md "Table 2".
inherit: ../paper.yaml
name: goal_boxes
model:
  kind: goal
  image_free: true
train:
  optimizer: adamw
  lr: 0.001
  weight_decay: 0.01
  epochs: 20
  batch_size: 32
  eval_every: 0
  threads: 1
