#include "model/baselines/yolo_prior.h"

namespace toi::model {

YoloPriorHeadImpl::YoloPriorHeadImpl(const ModelConfig& c) : input_size_(c.input_size) {
  mlp_ = register_module("mlp", torch::nn::Sequential(torch::nn::Linear(6, 16), torch::nn::ReLU(), torch::nn::Linear(16, 2)));
}

ModelOutput YoloPriorHeadImpl::forward(const HeadInputs& in, const torch::Tensor&) {
  return output_of(mlp_->forward(last_box_features(in.boxes.to(torch::kFloat), input_size_)), in.valid);
}

}  // namespace toi::model
