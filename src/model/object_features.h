#pragma once
// Object Feature Extraction (paper 4.2): the spatial feature f_{o,s} and the temporal feature
// f_{o,t} of every object, from its ROI features in the V (frame) and M (flow) backbone maps.
// Per-object work runs on the V valid objects of a batch, packed ([V, ...]); the across-object
// attention runs on the padded [B, N, ...] layout with a key padding mask.
#include <torch/torch.h>

#include <array>

#include "model/config.h"
#include "model/lstm.h"

namespace toi::model {

class ObjectFeatureExtractorImpl : public torch::nn::Module {
 public:
  // channels: C of the backbone maps. Creates only the parts the config uses.
  ObjectFeatureExtractorImpl(const ModelConfig& config, int64_t channels);

  // frame_roi_mean, flow_roi_mean: [V, C, R, R] (mean over T) -> f_{o,s} as tokens
  // [V, R*R, 2C] = MHSA(2C, heads) over the R*R cells of each object.
  torch::Tensor spatial(const torch::Tensor& frame_roi_mean, const torch::Tensor& flow_roi_mean);
  // frame_projection, flow_projection: [V, T, 4H] layer-1 LSTM input projections of the valid
  // objects; valid: [B, N] bool (V true entries, row-major) -> f_{o,t}: [B, N, H] (0 at padding)
  // = ReLU(LN(Linear(2H, H)(MHSA(2H, heads)(concat(LSTM_V, LSTM_M) at step T, across objects)))).
  torch::Tensor temporal(const torch::Tensor& frame_projection, const torch::Tensor& flow_projection,
                         const torch::Tensor& valid);

  Lstm frame_lstm() const { return frame_lstm_; }
  torch::nn::MultiheadAttention spatial_attention() const { return spatial_attention_; }
  Lstm flow_lstm() const { return flow_lstm_; }

 private:
  // Both LSTMs' last hidden states [V, H] each; at inference the two run side by side.
  std::array<torch::Tensor, 2> both_streams(const torch::Tensor& frame_projection, const torch::Tensor& flow_projection);

  torch::nn::MultiheadAttention spatial_attention_{nullptr};   // MHSA(2C, 8)
  Lstm frame_lstm_{nullptr}, flow_lstm_{nullptr};               // LSTM(C*R*R, H, 2) x 2
  torch::nn::MultiheadAttention temporal_attention_{nullptr};  // MHSA(2H, 8)
  torch::nn::Linear temporal_linear_{nullptr};                  // Linear(2H, H)
  torch::nn::LayerNorm temporal_norm_{nullptr};                 // LN(H)
};
TORCH_MODULE(ObjectFeatureExtractor);

// Scatters packed rows [V, ...] of the valid objects into [B, N, ...] (zeros at padding).
torch::Tensor scatter_valid(const torch::Tensor& packed, const torch::Tensor& valid);
// Key padding mask for attention across objects: [B, N] true = ignore; a clip without any valid
// object attends to all (its outputs are discarded) so that no NaN appears.
torch::Tensor object_padding_mask(const torch::Tensor& valid);

}  // namespace toi::model
