# Box-level heuristic baseline (no training): bottom edge y2 (frame-relative): objects lower on the screen are nearer.
# docs/baselines.md has the definition and its cross-validated figures.
inherit: ../paper.yaml
name: heuristic_bottom
model:
  kind: heuristic
baseline:
  heuristic: bottom
