# train: composes data, prep, model and eval: losses, batches, the trainer, evaluation runs,
# ablations. LibTorch + OpenCV (PR-curve PNG).
toi_library(toi_train SOURCES
  loss.cpp
  DEPS toi_eval toi_core TORCH)
