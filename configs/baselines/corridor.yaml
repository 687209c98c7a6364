# Box-level heuristic baseline (no training): share of the box inside the ego corridor, a fixed trapezoid ahead of the car.
# docs/baselines.md has the definition and its cross-validated figures.
inherit: ../paper.yaml
name: heuristic_corridor
model:
  kind: heuristic
baseline:
  heuristic: corridor
