#pragma once
// Config of training: loss, optimiser, schedule, backbone mode, checkpoints.
#include <string>

#include "core/config_fields.h"

namespace toi::train {

struct TrainConfig {
  int epochs = 10;                 // passes over the training clips
  int batch_size = 8;              // clips per step (objects padded to the batch's largest N)
  double lr = 1e-4;                // initial learning rate
  std::string schedule = "cosine"; // cosine | constant
  double momentum = 0.9;           // SGD momentum
  double weight_decay = 5e-4;      // SGD weight decay
  double focal_gamma = 2.0;        // focal loss gamma
  double focal_alpha = 0.25;       // focal loss alpha (weight of the positive class)
  std::string backbone_mode = "finetune";  // finetune | frozen
  std::string feature_cache = "memory";    // frozen mode: memory | disk (fp16, memory-mapped)
  int seed = 0;                    // seeds weights and clip order
  int threads = 2;                 // intra-op threads of LibTorch

  template <class V>
  void visit(V& v) {
    v.field("epochs", epochs, "passes over the training clips");
    v.field("batch_size", batch_size, "clips per step");
    v.field("lr", lr, "initial learning rate");
    v.choice("schedule", schedule, {"cosine", "constant"}, "learning-rate schedule");
    v.field("momentum", momentum, "SGD momentum");
    v.field("weight_decay", weight_decay, "SGD weight decay");
    v.field("focal_gamma", focal_gamma, "focal loss gamma");
    v.field("focal_alpha", focal_alpha, "focal loss alpha");
    v.choice("backbone_mode", backbone_mode, {"finetune", "frozen"}, "train backbones end to end, or freeze and cache their maps");
    v.choice("feature_cache", feature_cache, {"memory", "disk"}, "frozen mode: where backbone maps are cached");
    v.field("seed", seed, "seed of weights and clip order");
    v.field("threads", threads, "LibTorch intra-op threads");
  }
};

}  // namespace toi::train
