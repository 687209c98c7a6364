# tests of src/infer
toi_test(infer SOURCES
  inputs_test.cpp
  draw_test.cpp
  DEPS toi_infer toi_data toi_core)
