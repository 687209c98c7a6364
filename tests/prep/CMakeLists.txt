# tests of src/prep (the TorchScript segmenter test needs LibTorch, hence TORCH; the lane
# detector's acceptance test renders a small `toi synth` set, hence toi_synth)
toi_test(prep
  SOURCES flow_test.cpp lanes_test.cpp semantic_test.cpp cache_test.cpp shard_test.cpp
          torchscript_test.cpp ego_motion_test.cpp saliency_test.cpp
  DEPS toi_prep toi_prep_torch toi_synth
  TORCH)
