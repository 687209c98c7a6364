# Reliability: regression tests of every fuzz finding (checks shared with fuzz/checks.h) and
# fault tests (kill mid-write, full disk, corrupt files, edge inputs). docs/reliability.md.
toi_test(reliability SOURCES
  fuzz_regression_test.cpp
  manifest_regression_test.cpp
  atomic_write_fault_test.cpp
  edge_inputs_test.cpp
  DEPS toi_core toi_data toi_config toi_prep)
target_include_directories(test_reliability PRIVATE ${CMAKE_SOURCE_DIR})  # fuzz/checks.h
