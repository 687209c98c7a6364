# tests of src/data
toi_test(data SOURCES
  parsers_test.cpp
  parsers_realdata_test.cpp
  DEPS toi_data toi_core)
