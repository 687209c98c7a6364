# run: a trained run folder and its scores, below both training and inference: where each
# kind keeps its state (run_folder), clips -> batches (batch_builder), frozen backbone maps
# (backbone_cache), network scoring (scoring), box-level baselines' and ensembles' files and
# scores, and one score_run_clips for every kind. LibTorch (the network), no OpenCV of its own.
toi_library(toi_run SOURCES
  run_folder.cpp
  state_file.cpp
  batch_builder.cpp
  backbone_cache.cpp
  int8_calibration.cpp
  scoring.cpp
  box_scoring.cpp
  ensemble_scoring.cpp
  run_scoring.cpp
  explain.cpp
  DEPS toi_baselines toi_model toi_prep toi_data toi_eval toi_config toi_core
       nlohmann_json::nlohmann_json TORCH)
