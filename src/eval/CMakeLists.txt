# eval: metrics (AP, F1, accuracy, PR curve), per-drive evaluation, reports, the paper's tables,
# the MOTChallenge tracking metrics.
# Standard library (and core) only.
toi_library(toi_eval SOURCES
  metrics.cpp
  report.cpp
  paper_tables.cpp
  bootstrap.cpp
  per_rule.cpp
  seed_table.cpp
  mot_metrics.cpp
  box_matching.cpp
  smoothing.cpp
  reasons.cpp
  DEPS toi_core)
