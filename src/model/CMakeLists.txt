# The checkpoint container without LibTorch (read and verified before any tensor is unpickled;
# fuzzed by fuzz/fuzz_checkpoint.cpp, hence its own library).
toi_library(toi_model_format SOURCES checkpoint_format.cpp DEPS toi_core)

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
  DEPS toi_model_format toi_core
)
