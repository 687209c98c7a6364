# tests of src/model (tiny config: fast; the paper-size parameter count builds the paper model once)
toi_test(model TORCH
  SOURCES model_test.cpp weights_test.cpp roi_pool_test.cpp onednn_gemm_test.cpp device_test.cpp
          int8_backbone_test.cpp onednn_fault_test.cpp guidance_off_test.cpp
          baselines_test.cpp packed_linear_test.cpp inference_paths_test.cpp few_row_int8_test.cpp
          bf16_attention_test.cpp cell_layout_test.cpp few_row_bf16_test.cpp
  DEPS toi_model toi_config nlohmann_json::nlohmann_json
)
# onednn_fault_test runs oneDNN's convolution primitive itself (the headers of libdnnl-dev).
target_include_directories(test_model PRIVATE ${TOI_DNNL_INCLUDE_DIR})
target_link_libraries(test_model PRIVATE ${TOI_DNNL_LIBRARY})
