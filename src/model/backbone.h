#pragma once
// ResNet18 without avgpool / fc (paper: N_V, N_M, N_G), torchvision's layout and parameter names
// (conv1, bn1, layer1..layer4 with blocks .0/.1, conv1/bn1/conv2/bn2, downsample.0/.1), so that a
// torchvision state dict loads by name. Width configurable: stage channels w, 2w, 4w, 8w.
#include <torch/torch.h>

namespace toi::model {

class BasicBlockImpl : public torch::nn::Module {
 public:
  BasicBlockImpl(int64_t in_channels, int64_t out_channels, int64_t stride);
  torch::Tensor forward(const torch::Tensor& x);  // [K, in, H, W] -> [K, out, H/stride, W/stride]

 private:
  torch::nn::Conv2d conv1_{nullptr}, conv2_{nullptr};
  torch::nn::BatchNorm2d bn1_{nullptr}, bn2_{nullptr};
  torch::nn::Sequential downsample_{nullptr};
};
TORCH_MODULE(BasicBlock);

class ResNet18BackboneImpl : public torch::nn::Module {
 public:
  // width: stage-1 channels (64 = torchvision); output channels = 8 * width.
  explicit ResNet18BackboneImpl(int64_t width);
  // images: [K, 3, S, S] -> layer4 features [K, 8 * width, S/32, S/32] (memory format kept).
  torch::Tensor forward(const torch::Tensor& images);
  int64_t out_channels() const { return 8 * width_; }

 private:
  int64_t width_;
  torch::nn::Conv2d conv1_{nullptr};
  torch::nn::BatchNorm2d bn1_{nullptr};
  torch::nn::Sequential layer1_{nullptr}, layer2_{nullptr}, layer3_{nullptr}, layer4_{nullptr};
};
TORCH_MODULE(ResNet18Backbone);

}  // namespace toi::model
