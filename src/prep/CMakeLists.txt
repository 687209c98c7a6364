# prep: optical flow, semantic maps, lanes, the prepared-input cache. OpenCV + data, no LibTorch.
toi_library(toi_prep SOURCES
  cache.cpp
  ego_motion.cpp
  flow.cpp
  lane_eval.cpp
  lanes.cpp
  prepare.cpp
  semantic.cpp
  saliency.cpp
  DEPS toi_data toi_core ${OpenCV_LIBS} nlohmann_json::nlohmann_json spdlog::spdlog)
target_compile_definitions(toi_prep PRIVATE TOI_VERSION="${PROJECT_VERSION}")

# The TorchScript segmentation model (semantic source torchscript:FILE): the one LibTorch part of
# preprocessing, kept in its own library; its header exposes no LibTorch types.
toi_library(toi_prep_torch SOURCES torchscript_segmenter.cpp DEPS toi_prep TORCH)
