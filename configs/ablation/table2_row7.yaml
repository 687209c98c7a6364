# Table 2 row 7: training-free bottom-up saliency (OpenCV's fine-grained static saliency), scored
# as the mean saliency inside each box at the clip's last frame (docs/baselines.md).
inherit: ../paper.yaml
name: table2_row7_saliency_fine_grained
model:
  kind: saliency
  saliency_method: fine_grained
