#include "model/baselines/ohnbar_visual.h"

#include "core/error.h"

namespace toi::model {

OhnBarVisualHeadImpl::OhnBarVisualHeadImpl(const ModelConfig& c, int64_t channels) : images_(!c.image_free) {
  const int64_t h = c.hidden;
  if (!images_ && c.box_features == 0)
    throw Error("model.kind=ohnbar_visual with image_free=true needs its attributes: set model.box_features=28");
  auto ln = [&](const std::string& name) {
    return register_module(name, torch::nn::LayerNorm(torch::nn::LayerNormOptions({h})));
  };
  if (images_) {
    object_ = register_module("object", torch::nn::Linear(channels * c.roi_size * c.roi_size, h));
    object_norm_ = ln("object_norm");
    context_ = register_module("context", torch::nn::Linear(channels, h));
    context_norm_ = ln("context_norm");
  }
  head_ = register_module("head", torch::nn::Sequential(torch::nn::Linear(h, c.oie_hidden), torch::nn::ReLU(),
                                                        torch::nn::Linear(c.oie_hidden, 2)));
}

ModelOutput OhnBarVisualHeadImpl::forward(const HeadInputs& in, const torch::Tensor& box_embedding) {
  const torch::Tensor& valid = in.valid;
  torch::Tensor z;  // [B, N, H]
  if (images_) {
    z = torch::relu(object_norm_->forward(object_->forward(in.frame_roi_mean.flatten(2)))) +
        torch::relu(context_norm_->forward(context_->forward(in.semantic_maps.mean({2, 3})))).unsqueeze(1);
  }
  if (box_embedding.defined()) z = z.defined() ? z + box_embedding : box_embedding;
  return output_of(head_->forward(z), valid);
}

}  // namespace toi::model
