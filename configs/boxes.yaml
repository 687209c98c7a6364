# The image-free model (no frames, no backbones), chosen by nested by-drive cross-validation over
# the 14 shared TOI drives (docs/training.md "More sources: what the selection says"):
#   members  image_free/net.yaml (the image-free network on the 28 hand box features, 5 heads)
#            and image_free/xgb.yaml (XGBoost, depth 6), each trained by its own trainer on the
#            same split, combined by rank mean (each score's rank among its member's own training
#            scores, averaged, mapped back to the probability scale), then each track's score
#            smoothed over its own past (0.8 a frame; causal, so `toi predict` streams it as
#            `toi eval` scores it);
#   sources  Ohn-Bar's 8 KITTI drives (merged rank <= 2 important, pchip merge, weight 1), in
#            training only: inner CVs picked an Ohn-Bar candidate in 11 of 14 fold-seeds (seeds
#            0-1), among 6 candidates (this ensemble with / without Ohn-Bar, with / without
#            synthetic pre-training, depth-6 trees with / without Ohn-Bar). 4-fold CV over all 14
#            drives: pre-trained 68.2, without Ohn-Bar 67.9, this 67.6, pre-trained with Ohn-Bar
#            67.6, trees 65.1 / 64.0: the ensembles lie within 0.6, less than the nested
#            figure moves between seeds (68.0 / 66.8). The procedure against XGBoost alone on the
#            same folds: +7.0 [+0.3, +16.4] and +5.6 [+0.4, +14.1] AP (paired drive bootstrap);
#            against XGBoost with Ohn-Bar +5.3 [+0.5, +12.1] and +4.5 [+0.6, +9.5].
#   calibration  isotonic, fitted on out-of-fold scores of the training drives: on the nested
#            CV's out-of-fold scores the ECE falls from 4.3 to 1.3 (platt: 2.4).
# `--annotations` names the scored drives; the Ohn-Bar folder is found relative to this file
# (a checkout beside ../shared); elsewhere give it with --set data.sources[0].dir=DIR, or train
# without it with --set data.sources=.
inherit: paper.yaml
name: boxes
model:
  kind: ensemble
  members: [image_free/net.yaml, image_free/xgb.yaml]
  combine: rank_mean
  smooth: 0.8
data:
  sources:
    - dir: ../../shared/data/ohnbar/annontations
      format: ohnbar
      ohnbar_merge: pchip
      ohnbar_important_rank: 2
      weight: 1.0
eval:
  calibration: isotonic
