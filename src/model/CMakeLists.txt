# model: the importance network in LibTorch (no OpenCV).
toi_library(toi_model TORCH
  SOURCES
    backbone.cpp
    roi_pool.cpp
    lstm.cpp
    object_features.cpp
    guidance.cpp
    estimation.cpp
    importance_net.cpp
    weights.cpp
    model_info.cpp
  DEPS toi_core
)
