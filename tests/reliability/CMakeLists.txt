# Reliability: regression tests of every fuzz finding (checks shared with fuzz/checks.h) and
# fault tests (kill mid-write, full disk, corrupt files, edge inputs). docs/reliability.md.
toi_test(reliability SOURCES
  fuzz_regression_test.cpp
  manifest_regression_test.cpp
  atomic_write_fault_test.cpp
  edge_inputs_test.cpp
  corrupt_files_test.cpp
  full_disk_prepare_test.cpp
  DEPS toi_core toi_data toi_config toi_prep toi_model_format)
target_include_directories(test_reliability PRIVATE ${CMAKE_SOURCE_DIR})  # fuzz/checks.h

# The fault tests of the LibTorch-side readers and writers (checkpoints, .pth, TorchScript,
# train and predict on a full disk), apart so that test_reliability stays torch-free and in the
# sanitizer subset (scripts/sanitize.sh).
toi_test(reliability_torch SOURCES
  corrupt_weights_test.cpp
  checkpoint_kill_test.cpp
  full_disk_train_predict_test.cpp
  DEPS toi_infer toi_train toi_model toi_prep toi_prep_torch toi_data toi_core nlohmann_json::nlohmann_json
  TORCH)
