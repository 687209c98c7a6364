# tests of src/data
toi_test(data SOURCES
  parsers_test.cpp
  detections_test.cpp
  pchip_test.cpp
  parsers_realdata_test.cpp
  dataset_test.cpp
  dataset_realdata_test.cpp
  split_test.cpp
  stats_test.cpp
  DEPS toi_data toi_core nlohmann_json::nlohmann_json)
