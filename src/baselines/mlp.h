#pragma once
// A plain MLP on the standardised "box" features, in standard C++ (no LibTorch):
//   z [d] -> (Linear -> ReLU) x mlp_layers, width mlp_hidden -> Linear -> 1 logit -> sigmoid.
// Training: mean BCE over a minibatch of mlp_batch rows, Adam (beta 0.9 / 0.999, eps 1e-8,
// coupled L2 weight decay on every parameter, as torch.optim.Adam(weight_decay=...)), mlp_epochs
// passes over the rows in an order shuffled every epoch (Fisher-Yates). Init: He-uniform weights
// U(-sqrt(6 / fan_in), sqrt(6 / fan_in)), zero biases. Every random number comes from one
// splitmix64 stream seeded with config.seed, so a fit is deterministic for a seed (float
// arithmetic in a fixed order; no threads).
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "baselines/box_model.h"
#include "baselines/model_util.h"

namespace toi::baselines {

class MlpModel : public BoxModel {
 public:
  explicit MlpModel(const BaselineConfig& config);
  std::string kind() const override { return "mlp"; }
  std::string feature_set() const override { return "box"; }
  bool needs_fit() const override { return true; }
  void fit(const FeatureTable& train) override;
  std::vector<double> score(const FeatureTable& x) const override;
  // head + {"scaler", "layers": [{"in", "out", "w" [in * out], "b" [out]}, ...]}
  nlohmann::json save() const override;
  void load(const nlohmann::json& state) override;

  // One affine layer: y[j] = b[j] + sum_k x[k] w[k * out + j].
  struct Layer {
    int in = 0, out = 0;
    std::vector<float> w;  // [in * out], row k = input k
    std::vector<float> b;  // [out]
  };

 private:
  BaselineConfig config_;
  std::vector<std::string> names_;
  detail::Scaler scaler_;
  std::vector<Layer> layers_;  // mlp_layers hidden (ReLU) + the output layer (out = 1)
};

}  // namespace toi::baselines
