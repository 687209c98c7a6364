#include "model/baselines/zhang.h"

#include <cmath>

#include "core/error.h"

namespace toi::model {

ZhangHeadImpl::ZhangHeadImpl(const ModelConfig& c, int64_t channels) : images_(!c.image_free), hidden_(c.hidden) {
  const int64_t h = c.hidden;
  auto ln = [&](const std::string& name) {
    return register_module(name, torch::nn::LayerNorm(torch::nn::LayerNormOptions({h})));
  };
  if (images_) {
    node_ = register_module("node", torch::nn::Linear(channels * c.roi_size * c.roi_size, h));
    node_norm_ = ln("node_norm");
    global_ = register_module("global", torch::nn::Linear(channels, h));
    global_norm_ = ln("global_norm");
  } else {
    geometry_ = register_module("geometry", GeometryEncoder(c));
    global_token_ = register_parameter("global_token", torch::zeros({h}));
  }
  if (c.graph_layers < 1) throw Error("model.graph_layers must be >= 1");
  for (int l = 0; l < c.graph_layers; ++l) {
    const std::string s = std::to_string(l);
    theta_.push_back(register_module("theta" + s, torch::nn::Linear(h, h)));
    phi_.push_back(register_module("phi" + s, torch::nn::Linear(h, h)));
    weight_.push_back(register_module("gcn" + s, torch::nn::Linear(h, h)));
    norm_.push_back(ln("gcn_norm" + s));
  }
  head_ = register_module("head", torch::nn::Sequential(torch::nn::Linear(2 * h, c.oie_hidden), torch::nn::ReLU(),
                                                        torch::nn::Linear(c.oie_hidden, 2)));
}

torch::Tensor ZhangHeadImpl::graph_convolution(size_t l, const torch::Tensor& x, const torch::Tensor& key_valid) {
  torch::Tensor logits = torch::matmul(theta_[l]->forward(x), phi_[l]->forward(x).transpose(1, 2)) /
                         std::sqrt(static_cast<double>(hidden_));  // [B, M, M]
  logits = logits.masked_fill(key_valid.logical_not().unsqueeze(1), -1e9);
  torch::Tensor a = torch::softmax(logits, 2);
  return x + torch::relu(norm_[l]->forward(weight_[l]->forward(torch::matmul(a, x))));
}

ModelOutput ZhangHeadImpl::forward(const HeadInputs& in, const torch::Tensor&) {
  const torch::Tensor& valid = in.valid;
  const int64_t b = valid.size(0), n = valid.size(1);
  torch::Tensor nodes, global;  // [B, N, H], [B, H]
  if (images_) {
    nodes = torch::relu(node_norm_->forward(node_->forward(in.frame_roi_mean.flatten(2))));
    global = torch::relu(global_norm_->forward(global_->forward(in.semantic_maps.mean({2, 3}))));
  } else {
    nodes = geometry_->forward(in.boxes);
    global = global_token_.unsqueeze(0).expand({b, hidden_});
  }
  torch::Tensor x = torch::cat({global.unsqueeze(1), nodes}, 1);                                  // [B, 1 + N, H]
  torch::Tensor key_valid = torch::cat({torch::ones({b, 1}, torch::kBool), valid.to(torch::kBool)}, 1);
  for (size_t l = 0; l < theta_.size(); ++l) x = graph_convolution(l, x, key_valid);
  torch::Tensor objects = x.narrow(1, 1, n), g = x.select(1, 0).unsqueeze(1).expand({-1, n, -1});
  return output_of(head_->forward(torch::cat({objects, g}, 2)), valid);
}

}  // namespace toi::model
