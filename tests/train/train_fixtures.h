#pragma once
// Small datasets and tiny configs for the train tests, built in code, and the comparisons of
// two runs (weights of two checkpoints, metrics.jsonl without wall times).
#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "config/experiment.h"
#include "core/fs.h"
#include "core/text.h"
#include "model/importance_net.h"
#include "model/weights.h"
#include "prep/prepare.h"
#include "synth/generate.h"
#include "train/run_data.h"

namespace toi::test {

// Writes `drives` TOI annotation files (XXXX.txt) into `dir`: `frames` annotated frames each,
// 3 objects a frame moving with the frame index; object 1 (a box growing near the bottom centre)
// is important, objects 2 and 3 (small, at the sides) are not, so the geometry is learnable.
inline void write_toi_annotations(const std::string& dir, int drives, int frames) {
  make_dirs(dir);
  for (int d = 0; d < drives; ++d) {
    char name[16];
    std::snprintf(name, sizeof name, "%04d", d + 1);
    std::string text;
    for (int f = 0; f < frames; ++f) {
      const float grow = 2.0f * f + 10.0f * d;
      char line[128];
      std::snprintf(line, sizeof line, "%d 1 %.1f %.1f %.1f %.1f 1\n", f, 520.0f - grow,
                    200.0f - grow / 2, 720.0f + grow, 370.0f);
      text += line;
      std::snprintf(line, sizeof line, "%d 2 %.1f 150.0 %.1f 190.0 0\n", f, 40.0f + f,
                    80.0f + f);
      text += line;
      std::snprintf(line, sizeof line, "%d 3 %.1f 160.0 %.1f 185.0 0\n", f, 1150.0f - f,
                    1190.0f - f);
      text += line;
    }
    atomic_write(dir + "/" + name + ".txt", text);
  }
}

// The image-free geometry model at tiny sizes (T = 4), drives split, small steps.
inline ExperimentConfig tiny_image_free_config() {
  ExperimentConfig c;
  c.name = "tiny_boxes";
  c.data.clip_length = 4;
  c.data.split = "drives";
  c.data.test_drives = {"0002"};
  c.model.image_free = true;
  c.model.use_geometry = true;
  c.model.input_size = 64;
  c.model.hidden = 32;
  c.model.heads = 4;
  c.model.oie_hidden = 16;
  c.train.batch_size = 2;
  c.train.epochs = 3;
  c.train.lr = 0.01;
  c.train.checkpoint_every = 2;
  c.train.threads = 1;
  return c;
}

// The full model with backbones at tiny sizes (64 x 64, width 8, T = 4).
inline ExperimentConfig tiny_image_config() {
  ExperimentConfig c = tiny_image_free_config();
  c.name = "tiny";
  c.model.image_free = false;
  c.model.use_geometry = false;
  c.model.backbone_width = 8;
  c.model.roi_size = 4;
  c.prep.input_size = 64;
  return c;
}

// A real pipeline at `config`'s sizes: `toi synth` (2 drives x 10 frames, seed 3) into DIR/synth,
// then `toi prepare` (its lanes and semantic maps) into DIR/cache. Returns the sources to train on.
inline train::DataSources prepared_synth_set(const std::string& dir, const ExperimentConfig& config, int drives = 2,
                                             int frames = 10, int seed = 3) {
  synth::SynthConfig synth = config.synth;
  synth.drives = drives;
  synth.frames = frames;
  synth.seed = seed;
  synth.threads = 1;
  synth::GenerateOptions quiet_synth;
  quiet_synth.progress = false;
  synth::generate(synth, dir + "/synth", quiet_synth);
  prep::PrepConfig prep = config.prep;
  prep.input_size = config.model.input_size;
  prep.lanes = "culane:" + dir + "/synth/lanes";
  prep.semantic = "png:" + dir + "/synth/semantic";
  prep.threads = 1;
  prep::PrepareHooks hooks;
  hooks.progress = false;
  prep::prepare({dir + "/synth/raw", dir + "/synth/annotations/toi", dir + "/cache"}, prep, config.data, hooks);
  return {dir + "/synth/annotations/toi", dir + "/synth/raw", dir + "/cache"};
}

// Largest absolute difference between the parameters of two checkpoints of `config`.
inline double checkpoint_max_abs_diff(const std::string& a_path, const std::string& b_path,
                                      const model::ModelConfig& config) {
  model::ImportanceNet a(config), b(config);
  model::load_checkpoint(a_path, *a);
  model::load_checkpoint(b_path, *b);
  auto pb = b->named_parameters();
  double worst = 0;
  for (const auto& p : a->named_parameters())
    worst = std::max(worst, (p.value() - pb[p.key()]).abs().max().item<double>());
  return worst;
}

// RUN/metrics.jsonl without the wall-time field, one object an epoch.
inline std::vector<nlohmann::json> metrics_without_time(const std::string& run) {
  std::vector<nlohmann::json> out;
  const std::string text = read_file(run + "/metrics.jsonl");  // split_lines views into it
  for (const auto& line : split_lines(text)) {
    auto j = nlohmann::json::parse(std::string(line.text));
    j.erase("seconds");
    out.push_back(j);
  }
  return out;
}

}  // namespace toi::test
