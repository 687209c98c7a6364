#include "model/baselines/goal.h"

#include "model/object_features.h"

namespace toi::model {

GoalHeadImpl::GoalHeadImpl(const ModelConfig& c, int64_t channels)
    : images_(!c.image_free), k_(c.future_frames) {
  const int64_t h = c.hidden, g = c.goal_hidden, roi = channels * c.roi_size * c.roi_size;
  if (images_) {
    frame_lstm_ = register_module("frame_lstm", Lstm(roi, h, 1));
    flow_lstm_ = register_module("flow_lstm", Lstm(roi, h, 1));
    object_ = register_module("object", torch::nn::Linear(3 * h, h));
    object_norm_ = register_module("object_norm", torch::nn::LayerNorm(torch::nn::LayerNormOptions({h})));
  }
  geometry_ = register_module("geometry", GeometryEncoder(c));
  goal_ = register_module("goal", torch::nn::Sequential(torch::nn::Linear(2 + 2 * k_, g), torch::nn::ReLU(),
                                                        torch::nn::Linear(g, g), torch::nn::ReLU()));
  head_ = register_module("head", torch::nn::Sequential(torch::nn::Linear(h + g, c.oie_hidden), torch::nn::ReLU(),
                                                        torch::nn::Linear(c.oie_hidden, 2)));
}

ModelOutput GoalHeadImpl::forward(const HeadInputs& in, const torch::Tensor&) {
  const torch::Tensor& valid = in.valid;
  torch::Tensor object = geometry_->forward(in.boxes);  // [B, N, H]
  if (images_) {
    torch::Tensor flat_valid = valid.flatten().nonzero().squeeze(1);
    auto last_hidden = [&](Lstm& lstm, const torch::Tensor& projection) {  // [B, N, T, 4H] -> [B, N, H]
      return scatter_valid(lstm->forward_projected(projection.flatten(0, 1).index_select(0, flat_valid)), valid);
    };
    torch::Tensor joined = torch::cat({last_hidden(frame_lstm_, in.frame_projection),
                                       last_hidden(flow_lstm_, in.flow_projection), object}, 2);  // [B, N, 3H]
    object = torch::relu(object_norm_->forward(object_->forward(joined)));
  }
  torch::Tensor goal = goal_->forward(ego_state(in, k_));  // [B, G]
  torch::Tensor z = torch::cat({object, goal.unsqueeze(1).expand({-1, object.size(1), -1})}, 2);
  return output_of(head_->forward(z), valid);
}

}  // namespace toi::model
