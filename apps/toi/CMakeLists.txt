# The `toi` command line: parses arguments and calls into the modules, nothing more.
add_executable(toi
  main.cpp
  common.cpp
  cmd_config.cpp
  cmd_dataset.cpp
  cmd_synth.cpp
  cmd_prepare.cpp
  cmd_predict.cpp
  cmd_bench.cpp
  cmd_model_info.cpp
  cmd_train.cpp
  cmd_eval.cpp
  cmd_calibrate.cpp
  cmd_ablate.cpp
  cmd_cv.cpp
  cmd_detect.cpp
  cmd_track.cpp
  cmd_track_eval.cpp
)
target_link_libraries(toi PRIVATE toi_prep toi_prep_torch toi_infer toi_config toi_synth toi_data toi_core CLI11::CLI11 spdlog::spdlog fmt::fmt toi_warnings)
target_link_libraries(toi PRIVATE toi_model nlohmann_json::nlohmann_json)
target_link_libraries(toi PRIVATE toi_detect)
target_link_libraries(toi PRIVATE toi_train toi_eval toi_track)
toi_use_torch(toi)
toi_unity(toi)
