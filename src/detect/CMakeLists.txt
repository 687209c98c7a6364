# detect: a YOLO object detector exported to ONNX, run through OpenCV's DNN module (no LibTorch);
# its output is data::Detection rows, the tracker's input.
toi_library(toi_detect SOURCES
  onnx_detector.cpp
  DEPS toi_data toi_core opencv_core opencv_imgproc opencv_dnn)
