#pragma once
// Scoring clips with a model: batches of clips through the network in eval mode, each frame's
// backbone maps computed once (BackboneMapCache), scores attached back to their objects.
#include <functional>
#include <string>
#include <vector>

#include "eval/report.h"
#include "model/importance_net.h"
#include "run/backbone_cache.h"
#include "run/batch_builder.h"

namespace toi::run {

struct ScoringOptions {
  int batch_size = 8;
  bool progress = true;
  std::string label = "scoring";
};

// Scores every object of `clips` (the network is put in eval mode and left there). `maps`: a
// cache valid for the net's current backbones, or nullptr for a fresh in-memory one (no-op for
// image-free models). Objects come out in clip order, then slot order.
std::vector<eval::ScoredObject> score_clips(model::ImportanceNet& net, const BatchBuilder& builder,
                                            const std::vector<const data::Clip*>& clips,
                                            BackboneMapCache* maps, const ScoringOptions& options);

// Runs every batch of `clips` through the per-frame stages (net->prepare) and hands it to
// `each` with its head inputs, in clip order (no grad, eval mode; as score_clips).
void for_each_batch(model::ImportanceNet& net, const BatchBuilder& builder, const std::vector<const data::Clip*>& clips,
                    BackboneMapCache* maps, const ScoringOptions& options,
                    const std::function<void(const TrainBatch& batch, const model::HeadInputs& inputs)>& each);

// Scores of a batch's real objects: scores [B, N] -> one ScoredObject per real object.
void append_scores(const TrainBatch& batch, const torch::Tensor& scores,
                   std::vector<eval::ScoredObject>& out);

}  // namespace toi::run
