# The depth-6 trees of xgb.yaml on the 31 box features of baseline.cue_features (net_cues.yaml).
inherit: xgb.yaml
name: image_free_xgb_cues
baseline:
  cue_features: true
