# synth: the synthetic driving world (`toi synth`). OpenCV + data, no LibTorch.
toi_library(toi_synth SOURCES
  labels.cpp
  world.cpp
  sim.cpp
  render.cpp
  oxts.cpp
  detections.cpp
  generate.cpp
  DEPS toi_data toi_core opencv_core opencv_imgproc opencv_imgcodecs nlohmann_json::nlohmann_json Threads::Threads)
