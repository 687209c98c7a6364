#include "model/object_features.h"
#include "model/fp32_ops.h"

#include <ATen/Parallel.h>
#include <ATen/autocast_mode.h>

#include <array>

namespace toi::model {

torch::Tensor scatter_valid(const torch::Tensor& packed, const torch::Tensor& valid) {
  const int64_t b = valid.size(0), n = valid.size(1);
  std::vector<int64_t> shape{b * n};
  for (int64_t d = 1; d < packed.dim(); ++d) shape.push_back(packed.size(d));
  torch::Tensor index = valid.flatten().nonzero().squeeze(1).to(packed.device());
  torch::Tensor out = torch::zeros(shape, packed.options()).index_copy(0, index, packed);
  shape[0] = n;
  shape.insert(shape.begin(), b);
  return out.view(shape);
}

torch::Tensor object_padding_mask(const torch::Tensor& valid) {
  torch::Tensor none = valid.logical_not().all(1, /*keepdim=*/true);  // clips without any object
  return valid.logical_not() & none.logical_not();
}

ObjectFeatureExtractorImpl::ObjectFeatureExtractorImpl(const ModelConfig& config, int64_t channels) {
  using torch::nn::MultiheadAttentionOptions;
  const int64_t cells = static_cast<int64_t>(config.roi_size) * config.roi_size;
  const int64_t hidden = config.hidden;
  if (config.use_spatial) {
    spatial_attention_ = register_module(
        "spatial_attention", torch::nn::MultiheadAttention(MultiheadAttentionOptions(2 * channels, config.heads)));
  }
  if (config.use_temporal) {
    frame_lstm_ = register_module("frame_lstm", Lstm(channels * cells, hidden, config.lstm_layers));
    flow_lstm_ = register_module("flow_lstm", Lstm(channels * cells, hidden, config.lstm_layers));
    temporal_attention_ = register_module(
        "temporal_attention", torch::nn::MultiheadAttention(MultiheadAttentionOptions(2 * hidden, config.heads)));
    temporal_linear_ = register_module("temporal_linear", torch::nn::Linear(2 * hidden, hidden));
    temporal_norm_ = register_module("temporal_norm", torch::nn::LayerNorm(torch::nn::LayerNormOptions({hidden})));
  }
}

torch::Tensor ObjectFeatureExtractorImpl::spatial(const torch::Tensor& frame_roi_mean,
                                                  const torch::Tensor& flow_roi_mean) {
  torch::Tensor x = torch::cat({frame_roi_mean, flow_roi_mean}, 1).flatten(2);  // [V, 2C, R*R]
  x = x.permute({2, 0, 1});                                                      // [R*R, V, 2C]
  torch::Tensor y = std::get<0>(spatial_attention_->forward(x, x, x, {}, /*need_weights=*/false));
  return y.transpose(0, 1);  // [V, R*R, 2C]
}

std::array<torch::Tensor, 2> ObjectFeatureExtractorImpl::both_streams(const torch::Tensor& frame_projection,
                                                                      const torch::Tensor& flow_projection) {
  std::array<torch::Tensor, 2> out;
  std::array<Lstm, 2> lstms{frame_lstm_, flow_lstm_};
  const std::array<const torch::Tensor*, 2> in{&frame_projection, &flow_projection};
  if (torch::GradMode::is_enabled() || at::get_num_threads() < 2) {
    for (size_t s = 0; s < 2; ++s) out[s] = lstms[s]->forward_projected(*in[s]);
    return out;
  }
  // Inference: the two recurrences (32 small steps each) side by side, one thread each. Grad
  // mode and autocast are thread-local: the workers get the caller's (off, and as it was).
  const bool autocast = at::autocast::is_cpu_enabled();
  const at::ScalarType dtype = at::autocast::get_autocast_cpu_dtype();
  at::parallel_for(0, 2, 1, [&](int64_t begin, int64_t end) {
    torch::NoGradGuard no_grad;
    const bool was = at::autocast::is_cpu_enabled();
    const at::ScalarType was_dtype = at::autocast::get_autocast_cpu_dtype();
    at::autocast::set_cpu_enabled(autocast);
    at::autocast::set_autocast_cpu_dtype(dtype);
    for (int64_t s = begin; s < end; ++s) {
      const auto i = static_cast<size_t>(s);
      out[i] = lstms[i]->forward_projected(*in[i]);
    }
    at::autocast::set_cpu_enabled(was);
    at::autocast::set_autocast_cpu_dtype(was_dtype);
  });
  return out;
}

torch::Tensor ObjectFeatureExtractorImpl::temporal(const torch::Tensor& frame_projection,
                                                   const torch::Tensor& flow_projection,
                                                   const torch::Tensor& valid) {
  torch::Tensor h = torch::cat(both_streams(frame_projection, flow_projection), 1);  // [V, 2H]
  torch::Tensor x = scatter_valid(h, valid).transpose(0, 1);                          // [N, B, 2H]
  torch::Tensor y = masked_attention_fp32(temporal_attention_, x, x, x, object_padding_mask(valid));
  torch::Tensor f = torch::relu(layer_norm_fp32(temporal_norm_, temporal_linear_->forward(y.transpose(0, 1))));
  return f * valid.unsqueeze(2).to(f.dtype());  // [B, N, H]
}

}  // namespace toi::model
