# The image-free network of net.yaml on the 31 box features of baseline.cue_features: the 28 and
# path_ground, toward_path, turn_side, which state the path, lateral and turn cues each in one
# column (src/baselines/features.h), so a reason can name them (docs/reasons.md).
inherit: net.yaml
name: image_free_net_cues
model:
  box_features: 31
