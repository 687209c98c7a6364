# train: composes run, data, prep, model and eval: losses, the trainer, box-baseline and ensemble
# fitting, data-parallel ranks (c10d Gloo), evaluation runs, ablations, cross-validation, the score
# calibration's out-of-fold fit. LibTorch + OpenCV (PR-curve and reliability PNGs) + Gloo (Debian
# libgloo-dev: the headers c10d's ProcessGroupGloo.hpp includes).
toi_library(toi_train SOURCES
  loss.cpp
  run_data.cpp
  distributed.cpp
  trainer.cpp
  baseline_run.cpp
  ensemble_run.cpp
  pr_plot.cpp
  evaluate_run.cpp
  calibrate.cpp
  ablate.cpp
  cross_validation.cpp
  score_calibration_fit.cpp
  cv_calibration.cpp
  counterfactual.cpp
  DEPS toi_run toi_baselines toi_model toi_prep toi_data toi_eval toi_config toi_core ${OpenCV_LIBS}
       nlohmann_json::nlohmann_json spdlog::spdlog toi_gloo TORCH)
