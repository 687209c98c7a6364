# train: composes data, prep, model and eval: losses, batches, frozen-backbone map caches, the
# trainer, data-parallel ranks (c10d Gloo), evaluation runs, ablations. LibTorch + OpenCV
# (PR-curve PNG) + Gloo (Debian libgloo-dev: the headers c10d's ProcessGroupGloo.hpp includes).
toi_library(toi_train SOURCES
  loss.cpp
  batch_builder.cpp
  backbone_cache.cpp
  run_data.cpp
  scoring.cpp
  distributed.cpp
  trainer.cpp
  baseline_run.cpp
  ensemble_run.cpp
  run_scoring.cpp
  pr_plot.cpp
  evaluate_run.cpp
  ablate.cpp
  cross_validation.cpp
  DEPS toi_baselines toi_model toi_prep toi_data toi_eval toi_config toi_core ${OpenCV_LIBS}
       nlohmann_json::nlohmann_json spdlog::spdlog toi_gloo TORCH)
