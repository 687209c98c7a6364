# tests of src/infer
toi_test(infer SOURCES
  inputs_test.cpp
  clip_mean_test.cpp
  draw_test.cpp
  streaming_test.cpp
  predict_test.cpp
  precision_test.cpp
  video_input_test.cpp
  bench_test.cpp
  DEPS toi_infer toi_train toi_model toi_prep toi_data toi_core
  TORCH)
