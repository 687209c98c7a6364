# The checkpoint container without LibTorch (read and verified before any tensor is unpickled;
# fuzzed by fuzz/fuzz_checkpoint.cpp, hence its own library).
toi_library(toi_model_format SOURCES checkpoint_format.cpp DEPS toi_core)

# oneDNN (the library LibTorch already links for its convolutions): its headers come from
# libdnnl-dev; fp32 matrix products run on its AVX-512 GEMM (model/onednn_gemm.h).
find_path(TOI_DNNL_INCLUDE_DIR oneapi/dnnl/dnnl.hpp REQUIRED)
find_library(TOI_DNNL_LIBRARY NAMES dnnl REQUIRED)

# model: the importance network in LibTorch (no OpenCV).
toi_library(toi_model TORCH
  SOURCES
    backbone.cpp
    int8_backbone.cpp
    roi_pool.cpp
    lstm.cpp
    object_features.cpp
    guidance.cpp
    folded_spatial.cpp
    cell_layout.cpp
    estimation.cpp
    importance_net.cpp
    weights.cpp
    model_info.cpp
    onednn_gemm.cpp
    machine.cpp
    baselines/baseline_head.cpp
    baselines/goal.cpp
    baselines/zhang.cpp
    baselines/li.cpp
    baselines/ohnbar_visual.cpp
    baselines/yolo_prior.cpp
    packed_linear.cpp
    few_row_int8.cpp
    few_row_bf16.cpp
    bf16_attention.cpp
  DEPS toi_model_format toi_core
)
target_include_directories(toi_model PRIVATE ${TOI_DNNL_INCLUDE_DIR})
target_link_libraries(toi_model PRIVATE ${TOI_DNNL_LIBRARY})
