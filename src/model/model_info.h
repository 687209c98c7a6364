#pragma once
// What a config builds, before training: parameters per module, FLOPs per clip, active switches
// (`toi model-info`).
#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "model/config.h"

namespace toi::model {

struct ModelInfo {
  int64_t params_total = 0;
  std::vector<std::pair<std::string, int64_t>> params_by_module;  // top-level submodules
  double flops_per_clip = 0;                                      // 2 x multiply-adds, one clip
  std::vector<std::pair<std::string, double>> flops_by_part;      // backbones, lstm_projection, ...
  std::vector<std::pair<std::string, bool>> switches;             // name -> active
  int64_t clip_length = 0, objects = 0;
};

// Builds the model of `config` to count its parameters (the paper model takes ~700 MB) and
// counts the FLOPs of one clip of `clip_length` frames with `objects` valid objects.
ModelInfo describe_model(const ModelConfig& config, int64_t clip_length, int64_t objects);

// FLOPs (2 x multiply-adds of convolutions, matrix products and attention) of one clip.
// inference: as eval mode without grad runs it (model.fold_heads: the spatial path folded,
// model/folded_spatial.h); else as training runs it.
std::vector<std::pair<std::string, double>> flops_per_clip(const ModelConfig& config, int64_t clip_length,
                                                           int64_t objects, bool inference = false);
// The heads' work at inference (eval mode, no grad) for one clip of `objects` valid objects, split
// by what bounds each part, for `toi bench`'s floor of the heads stage:
//   "products"    the large matrix products: the spatial MHSA's Q/K/V, DISG's (folded) query, scene
//                 projection and scene keys / values;
//   "attention"   S = Q K^T and P V of the spatial MHSA and of DISG;
//   "read"        the OIE's products over the cells (few rows for many weights: `weights` read once);
//   "recurrence"  the LSTM steps (both streams, every layer, and the upper layers' input products);
//   "small"       the rest: temporal attention, TRG, geometry, the OIE's MLP.
// The parts' FLOPs sum to flops_per_clip(inference) less its backbones and lstm_projection.
struct HeadsPart {
  std::string kind;
  double flops = 0;
  double weights = 0;  // "read" only: parameters read once a call
};
std::vector<HeadsPart> heads_parts(const ModelConfig& config, int64_t clip_length, int64_t objects);
// Multiply-adds of one ResNet18 (no avgpool / fc) image of size S x S at stage-1 width w.
double resnet18_macs(int64_t width, int64_t size);

}  // namespace toi::model
