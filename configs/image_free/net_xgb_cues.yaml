# net_xgb.yaml's ensemble (rank mean, smoothed) on the 31 box features of baseline.cue_features:
# its members are net_cues.yaml and xgb_cues.yaml (a candidate of the nested selection,
# docs/reasons.md "Cue features").
inherit: ../paper.yaml
name: image_free_net_xgb_cues
model:
  kind: ensemble
  members: [net_cues.yaml, xgb_cues.yaml]
  combine: rank_mean
  smooth: 0.8
