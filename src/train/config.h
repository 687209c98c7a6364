#pragma once
// Config of training: loss, optimiser, schedule, backbone mode, checkpoints.
#include <string>

#include "core/config_fields.h"

namespace toi::train {

// Data-parallel training (train/distributed.h): only read when WORLD_SIZE > 1 or --nproc N > 1.
struct DistributedConfig {
  int timeout_s = 1800;  // seconds a rank waits for the others (rendezvous, each all-reduce, and
                         // rank 0's evaluation between epochs) before it stops with an error
  int bucket_mb = 25;    // gradient all-reduce bucket size (MiB), as PyTorch DDP's default

  template <class V>
  void visit(V& v) {
    v.field("timeout_s", timeout_s, "seconds a rank waits for the others before it stops with an error");
    v.field("bucket_mb", bucket_mb, "gradient all-reduce bucket size (MiB)");
  }
};

struct TrainConfig {
  int epochs = 10;                 // passes over the training clips
  int batch_size = 8;              // clips per step (objects padded to the batch's largest N)
  double lr = 1e-4;                // initial learning rate
  std::string schedule = "cosine"; // cosine | constant
  std::string optimizer = "sgd";   // sgd (the paper's) | adamw (decoupled weight decay; for
                                   // models trained from scratch, e.g. configs/boxes.yaml)
  double momentum = 0.9;           // SGD momentum (adamw: beta1 = 0.9, beta2 = 0.999)
  double weight_decay = 5e-4;      // SGD weight decay / AdamW decoupled weight decay
  double focal_gamma = 2.0;        // focal loss gamma
  double focal_alpha = 0.25;       // focal loss alpha (weight of the positive class)
  std::string backbone_mode = "finetune";  // finetune | frozen
  std::string feature_cache = "memory";    // frozen mode: memory | disk (fp16, memory-mapped)
  std::string autocast = "fp32";   // fp32 | bf16: each step's forward under CPU bf16 autocast (frozen mode,
                                   // CPUs with AVX-512; weights, gradients, optimiser and loss stay fp32)
  int feature_cache_mb = 4096;     // in-memory backbone maps (fp32), LRU bound in MiB; 0 = unbounded
  std::string feature_cache_dir;   // disk cache root (empty: RUN/backbone_maps)
  int checkpoint_every = 50;       // also checkpoint every this many steps within an epoch (0: off)
  int eval_every = 1;              // evaluate the test split every this many epochs (0: only last)
  int seed = 0;                    // seeds weights and clip order
  std::string init_from;           // a network run folder (e.g. trained on `toi synth` drives):
                                   // its checkpoint's weights start a fresh run of the same
                                   // model config (pre-training, then fine-tuning); the box
                                   // feature statistics are fitted again on this run's data
  double counterfactual_weight = 0; // > 0: each guidance factor's pass with it switched off is also
                                   // trained on its counterfactual world's labels (a set toi synth
                                   // made: annotations/rules/), weighted so; train/counterfactual.h
  int threads = 2;                 // intra-op threads of LibTorch (of each rank)
  DistributedConfig distributed;   // data-parallel ranks (WORLD_SIZE / --nproc)

  template <class V>
  void visit(V& v) {
    v.field("epochs", epochs, "passes over the training clips");
    v.field("batch_size", batch_size, "clips per step");
    v.field("lr", lr, "initial learning rate");
    v.choice("schedule", schedule, {"cosine", "constant"}, "learning-rate schedule");
    v.choice("optimizer", optimizer, {"sgd", "adamw"}, "optimiser: SGD with momentum (paper) or AdamW");
    v.field("momentum", momentum, "SGD momentum");
    v.field("weight_decay", weight_decay, "SGD weight decay (adamw: decoupled weight decay)");
    v.field("focal_gamma", focal_gamma, "focal loss gamma");
    v.field("focal_alpha", focal_alpha, "focal loss alpha");
    v.choice("backbone_mode", backbone_mode, {"finetune", "frozen"}, "train backbones end to end, or freeze and cache their maps");
    v.choice("feature_cache", feature_cache, {"memory", "disk"}, "frozen mode: where backbone maps are cached");
    v.choice("autocast", autocast, {"fp32", "bf16"},
             "forward of each step under bf16 autocast (frozen mode, CPUs with AVX-512; fp32 weights, loss and updates)");
    v.field("feature_cache_mb", feature_cache_mb, "in-memory backbone maps, LRU bound (MiB; 0 = unbounded)");
    v.field("feature_cache_dir", feature_cache_dir, "disk cache of backbone maps (empty: RUN/backbone_maps)");
    v.field("checkpoint_every", checkpoint_every, "checkpoint every this many steps within an epoch (0 = only per epoch)");
    v.field("eval_every", eval_every, "evaluate the test split every this many epochs (0 = only after the last)");
    v.field("seed", seed, "seed of weights and clip order");
    v.field("init_from", init_from,
            "start from the weights of this network run's checkpoint (same model config; e.g. pre-trained on "
            "toi synth drives), box feature statistics refitted on this run's data");
    v.field("counterfactual_weight", counterfactual_weight,
            "weight of the loss that trains each guidance factor's pass with it off on the labels of its "
            "counterfactual world (toi synth sets; 0 = off; docs/reasons.md)");
    v.field("threads", threads, "LibTorch intra-op threads (of each rank)");
    v.section("distributed", distributed);
  }
};

}  // namespace toi::train
