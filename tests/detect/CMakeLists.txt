# tests of src/detect: the decoding on constructed tensors, and tiny ONNX networks with a known
# output (fixtures/, written by make_yolo_fixture.py) through OpenCV's DNN module.
toi_test(detect SOURCES onnx_detector_test.cpp DEPS toi_detect toi_config toi_core)
# The real YOLOX-Nano export on the real KITTI frames of ../shared/data, against a reference
# decode in Python with Debian's OpenCV (python3-opencv) and the drive's TOI boxes.
if(TOI_BUILD_PYTHON)
  add_test(NAME detect_yolox_realdata COMMAND ${Python_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/yolox_realdata_test.py)
  set_tests_properties(detect_yolox_realdata PROPERTIES LABELS "realdata;detect" TIMEOUT 600
    ENVIRONMENT "TOI_BIN=$<TARGET_FILE:toi>;TOI_SHARED_DATA=${TOI_SHARED_DATA_DIR}")
endif()
