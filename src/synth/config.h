#pragma once
// Config of the synthetic driving world (`toi synth`).
#include <string>
#include <vector>

#include "core/config_fields.h"

namespace toi::synth {

struct SynthConfig {
  int drives = 4;            // number of drives
  int frames = 120;          // frames per drive (10 FPS)
  int seed = 1;              // world seed: same seed, byte-identical output
  double label_noise = 0.0;  // fraction of labels flipped at random
  std::vector<std::string> scenarios;  // empty: all scenarios, mixed

  template <class V>
  void visit(V& v) {
    v.field("drives", drives, "number of drives");
    v.field("frames", frames, "frames per drive (10 FPS)");
    v.field("seed", seed, "world seed");
    v.field("label_noise", label_noise, "fraction of labels flipped at random");
    v.field("scenarios", scenarios, "scenario names to draw from (empty: all)");
  }
};

}  // namespace toi::synth
