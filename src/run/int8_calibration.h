#pragma once
// RUN/int8_calibration.json: the activation ranges of a run's backbones for their int8 copies
// (model.precision int8; model/int8_backbone.h), made by `toi calibrate --run RUN` from training
// frames, bound to the backbone weights they were measured on.
//
// {"format": "toi-int8-calibration", "version": 1, "backbone_parameters": "<hash>",
//  "images": K, "frames": [["drive", frame], ...],
//  "ranges": {"frame": [[lo, hi] x 29], "flow": [...], "semantic": [...]}}
#include <map>
#include <string>
#include <utility>
#include <vector>

#include "model/importance_net.h"
#include "run/batch_builder.h"

namespace toi::run {

struct Int8Calibration {
  std::string backbone_parameters;  // backbone_parameters_hash of the weights measured
  std::vector<std::pair<std::string, int>> frames;  // (drive, frame) images used, in order
  std::map<model::BackboneKind, model::BackboneRanges> ranges;  // per backbone of the model
};

std::string calibration_path(const std::string& run_dir);  // RUN/int8_calibration.json

// Ranges of every backbone of `net` over the images of `frames` (V, M, G as the model reads
// them), through the fp32 graph, in batches: deterministic for the same weights and images.
Int8Calibration calibrate_backbones(model::ImportanceNet& net, const BatchBuilder& builder,
                                    const std::vector<std::pair<std::string, int>>& frames);

void write_calibration(const std::string& path, const Int8Calibration& calibration);  // atomic
// Throws toi::Error naming the file when it is missing ("run `toi calibrate`"), not JSON, of
// another format, or malformed.
Int8Calibration read_calibration(const std::string& path);

// When config.model.precision is int8: reads RUN's calibration, checks it was made on these
// backbone weights, and installs the int8 backbones (7-bit activations where the CPU lacks
// VNNI); the heads' large products run in int8 too (ImportanceNet::set_heads_precision; they
// need no calibration: their activation ranges are measured per call). fp32 heads and no int8
// backbones for fp32 / bf16; no backbones for models without them.
void install_backbone_precision(model::ImportanceNet& net, const std::string& run_dir);

}  // namespace toi::run
