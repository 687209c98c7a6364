# Box-level heuristic baseline (no training): area x (1 - 2 |cx - 0.5|): large objects near the image centre first.
# docs/baselines.md has the definition and its cross-validated figures.
inherit: ../paper.yaml
name: heuristic_area_centrality
model:
  kind: heuristic
baseline:
  heuristic: area_centrality
