#pragma once
// A TorchScript semantic segmentation model run from C++ (library toi_prep_torch; this header
// exposes no LibTorch types). Conventions (docs/prepare.md):
//   input:  [1, 3, H, W] float32 RGB in [0, 1], normalised with ImageNet mean (0.485, 0.456,
//           0.406) and std (0.229, 0.224, 0.225); H, W = config.segmenter_size (0: frame size);
//   output: [1, 19, H', W'] logits over the Cityscapes train ids, or a dict whose key "out" holds
//           them (as torchvision's DeepLabv3 returns); resized bilinearly to the frame when
//           H', W' differ; argmax over the 19 channels -> train ids.
#include <memory>
#include <string>

#include "prep/semantic.h"

namespace toi::prep {

// Loads FILE with torch::jit::load (throws toi::Error naming it when that fails); inference
// uses `threads` intra-op threads and is serialised by an internal lock (thread-safe).
std::unique_ptr<Segmenter> make_torchscript_segmenter(const std::string& file, int threads,
                                                      int segmenter_size = 0);

}  // namespace toi::prep
