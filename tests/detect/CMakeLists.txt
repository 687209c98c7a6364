# tests of src/detect: the decoding on constructed tensors, and tiny ONNX networks with a known
# output (fixtures/, written by make_yolo_fixture.py) through OpenCV's DNN module.
toi_test(detect SOURCES onnx_detector_test.cpp DEPS toi_detect toi_config toi_core)
