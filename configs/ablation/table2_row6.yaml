# Table 2 row 6: training-free bottom-up saliency (OpenCV's spectral residual), scored as the mean
# saliency inside each box at the clip's last frame; stands in for the paper's SOD rows (MENet,
# A2S, PGNet), which a user would have to supply as trained networks (docs/baselines.md).
inherit: ../paper.yaml
name: table2_row6_saliency_spectral
model:
  kind: saliency
  saliency_method: spectral
