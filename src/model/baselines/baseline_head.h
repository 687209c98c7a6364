#pragma once
// The Table 2 baselines (docs/baselines.md "Table 2") as per-clip heads of the shared network.
//
// ImportanceNet builds one of these in place of its own heads when model.kind is a Table 2 kind
// (goal | zhang | li | ohnbar_visual | yolo), so that the same backbones, ROI pooling, LSTM
// input projections, batch builder, trainer, losses, checkpoints, `toi cv`, `toi predict` and
// `toi model-info` serve every row. What the head reads from the shared per-frame stages is
// declared by BaselineNeeds; ImportanceNet::prepare() computes exactly that.
#include <torch/torch.h>

#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "model/batch.h"
#include "model/config.h"
#include "model/head_inputs.h"
#include "model/lstm.h"

namespace toi::model {

// Which shared per-frame results a baseline head reads (all false: boxes / ego only).
struct BaselineNeeds {
  bool roi_mean = false;     // frame_roi_mean (and flow_roi_mean with flow)
  bool projection = false;   // frame_projection (and flow_projection with flow), by the head's LSTMs
  bool flow = false;         // the M stream (flow backbone) besides V
  bool scene = false;        // semantic_maps := the last frame's V map (scene / global node)
  bool images() const { return roi_mean || projection || scene; }
};

class BaselineHeadImpl : public torch::nn::Module {
 public:
  // in: the shared stages' results (BaselineNeeds); box_embedding: [B, N, H] of the hand-feature
  // encoder (model.box_features > 0), else undefined. -> scores, logits (0 at padding); aux_loss
  // when the baseline has auxiliary supervision, is training and in has its targets.
  virtual ModelOutput forward(const HeadInputs& in, const torch::Tensor& box_embedding) = 0;
  // The LSTM of a stream (0 = V, 1 = M) whose layer-1 input projection prepare() computes
  // (needs().projection); nullptr otherwise.
  virtual Lstm lstm(int stream) const { return nullptr; }
};

// true for goal | zhang | li | ohnbar_visual | yolo.
bool is_table2_kind(const std::string& kind);
// What the kind reads, for this config (image_free: never images).
BaselineNeeds baseline_needs(const ModelConfig& config);
// The head of config.kind; channels = C of the backbone maps. Throws toi::Error for another kind.
std::shared_ptr<BaselineHeadImpl> make_baseline_head(const ModelConfig& config, int64_t channels);
// FLOPs (2 x multiply-adds) of the head of config.kind for one clip of t frames and n objects,
// by part (backbones excluded; model_info adds them).
std::vector<std::pair<std::string, double>> baseline_head_flops(const ModelConfig& config, int64_t t,
                                                                int64_t n);

// ---- pieces shared by the baselines ----------------------------------------------------------
// Logits [B, N, 2] -> ModelOutput with scores = softmax[:, :, 1] * valid.
ModelOutput output_of(const torch::Tensor& logits, const torch::Tensor& valid);
// Features of the last frame's box alone: boxes [B, N, T, 4] input px -> [B, N, 6] =
// (cx, cy, w, h) / S, log(w h / S^2), log(w / h).
torch::Tensor last_box_features(const torch::Tensor& boxes, double input_size);
// The ego state [B, 2 + 2K]: (speed / 10, E / 10, future speed / 10 .., future E / 10 ..), zeros
// where a field is undefined; with k = 0 only the first two.
torch::Tensor ego_state(const HeadInputs& in, int64_t k);

}  // namespace toi::model
