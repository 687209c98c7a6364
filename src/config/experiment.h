#pragma once
// The experiment config: every module's own config struct, nested. YAML <-> struct lives here
// and only here (experiment.cpp); each module's constructor takes only its own struct.
#include <string>
#include <vector>

#include "baselines/config.h"
#include "data/config.h"
#include "detect/config.h"
#include "eval/config.h"
#include "infer/config.h"
#include "model/config.h"
#include "prep/config.h"
#include "synth/config.h"
#include "track/config.h"
#include "train/config.h"

namespace toi {

struct ExperimentConfig {
  std::string name = "toi";  // free-form run name, copied into reports
  data::DataConfig data;
  synth::SynthConfig synth;
  prep::PrepConfig prep;
  model::ModelConfig model;
  baselines::BaselineConfig baseline;
  train::TrainConfig train;
  eval::EvalConfig eval;
  infer::InferConfig infer;
  track::TrackConfig track;
  detect::DetectConfig detect;

  template <class V>
  void visit(V& v) {
    v.field("name", name, "free-form run name");
    v.section("data", data);
    v.section("synth", synth);
    v.section("prep", prep);
    v.section("model", model);
    v.section("baseline", baseline);
    v.section("train", train);
    v.section("eval", eval);
    v.section("infer", infer);
    v.section("track", track);
    v.section("detect", detect);
  }
};

// Loads a YAML file over the defaults. A file may start with `inherit: other.yaml` (relative to
// itself) to build on another file. Unknown keys, wrong types and bad choices throw toi::Error
// naming the file, the line and the key.
ExperimentConfig load_config(const std::string& path);

// Applies YAML text over `config` (same rules as load_config; `origin` names it in errors).
void apply_yaml(ExperimentConfig& config, const std::string& yaml_text, const std::string& origin);

// Applies one override "section.key=value" (e.g. "model.use_trg=false").
void apply_override(ExperimentConfig& config, const std::string& assignment);

// The resolved config as YAML, each field with its help as a comment.
std::string to_yaml(const ExperimentConfig& config);

// Every settable key with its type and help, one per line ("model.use_trg  bool  ...").
std::vector<std::string> list_keys();

}  // namespace toi
