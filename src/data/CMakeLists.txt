# data: parsers of every real format, drives, clips, splits, statistics. No LibTorch, no OpenCV.
toi_library(toi_data SOURCES
  types.cpp
  parsers.cpp
  rule_labels.cpp
  pchip.cpp
  dataset.cpp
  split.cpp
  stats.cpp
  DEPS toi_core)
