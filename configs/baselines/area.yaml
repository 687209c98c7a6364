# Box-level heuristic baseline (no training): box area w x h (frame-relative): nearer and larger objects first.
# docs/baselines.md has the definition and its cross-validated figures.
inherit: ../paper.yaml
name: heuristic_area
model:
  kind: heuristic
baseline:
  heuristic: area
