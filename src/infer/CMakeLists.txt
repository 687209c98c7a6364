# infer: `toi predict` (boxes files, drive folders, tables, annotated video), the streaming
# estimator and the end-to-end benchmark. Composes run, data, prep and
# model; links no training code.
toi_library(toi_infer SOURCES
  boxes_file.cpp
  detect_frames.cpp
  drive_folder.cpp
  frame_source.cpp
  yaw_source.cpp
  writers.cpp
  draw.cpp
  clip_mean.cpp
  streaming_estimator.cpp
  precision.cpp
  predict.cpp
  box_baseline_frames.cpp
  bench.cpp
  camera_motion.cpp
  DEPS toi_detect toi_track toi_eval toi_run toi_model toi_prep toi_prep_torch toi_config toi_data toi_core opencv_core opencv_imgproc opencv_imgcodecs opencv_videoio
       nlohmann_json::nlohmann_json spdlog::spdlog
  TORCH)
# `toi bench` records the commit it was built from (toi_build_commit.h).
toi_use_build_commit(toi_infer)
