# eval: metrics (AP, F1, accuracy, PR curve), per-drive evaluation, reports, the paper's tables,
# the MOTChallenge tracking metrics, score calibration (Platt, isotonic; ECE, reliability).
# Standard library and core only, and nlohmann-json (header-only) for the calibration file.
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
  score_calibration.cpp
  DEPS toi_core nlohmann_json::nlohmann_json)
