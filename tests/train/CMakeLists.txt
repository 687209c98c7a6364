# tests of src/train
toi_test(train
  SOURCES loss_test.cpp overfit_test.cpp trainer_test.cpp
          frozen_test.cpp resume_process_test.cpp cross_validation_test.cpp
          distributed_test.cpp distributed_process_test.cpp ablate_test.cpp ensemble_run_test.cpp nested_cv_test.cpp finetune_test.cpp
          explain_run_test.cpp score_calibration_fit_test.cpp cv_calibration_test.cpp counterfactual_test.cpp
  DEPS toi_train toi_synth toi_prep nlohmann_json::nlohmann_json TORCH)
# The resume and data-parallel tests run the real `toi train` binary (killed with SIGKILL
# mid-epoch, several ranks over loopback).
target_compile_definitions(test_train PRIVATE TOI_BINARY="$<TARGET_FILE:toi>")
if(NOT TOI_SANITIZE)  # the sanitizer subset runs none of those (scripts/sanitize.sh builds toi for them with TOI_SANITIZE_ALL=1)
  add_dependencies(test_train toi)
endif()
