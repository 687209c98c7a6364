# Image-free geometry model (beyond the paper): no frames, no backbones. Objects are described by
# their box trajectory over T (position, size and their changes), refined by the Traffic Rule
# Guidance on the lanes, plus an embedding of the ego yaw rate E and its intention class.
inherit: paper.yaml
name: boxes
model:
  image_free: true
  use_geometry: true
