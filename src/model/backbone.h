#pragma once
// ResNet18 without avgpool / fc (paper: N_V, N_M, N_G), torchvision's layout and parameter names
// (conv1, bn1, layer1..layer4 with blocks .0/.1, conv1/bn1/conv2/bn2, downsample.0/.1), so that a
// torchvision state dict loads by name. Width configurable: stage channels w, 2w, 4w, 8w.
#include <torch/torch.h>

#include <memory>
#include <utility>
#include <vector>

#include "model/tensor_stamp.h"

namespace toi::model {

// A convolution (no bias) followed by BatchNorm. In training, or whenever gradients are
// recorded, exactly the two modules; in eval mode without grad one convolution with the
// BatchNorm folded in (weight scaled per output channel, a bias added), which saves a pass over
// every activation map. The folded weights are cached until the convolution weight or any
// BatchNorm tensor changes (data pointer or version counter).
class ConvBn {
 public:
  ConvBn(torch::nn::Conv2d conv, torch::nn::BatchNorm2d bn, int64_t stride, int64_t padding);
  torch::Tensor forward(const torch::Tensor& x);  // [K, in, H, W] -> [K, out, H/stride, W/stride]
  int64_t folds() const { return folds_; }       // times the folded weights were (re)computed
  // The eval-mode folded weight [out, in, k, k] and bias [out] (computed when stale).
  std::pair<torch::Tensor, torch::Tensor> folded();
  int64_t stride() const { return stride_; }
  int64_t padding() const { return padding_; }
  // Whether this convolution, when its weight gradient is computed, runs as a subsampling and a
  // stride-1 convolution instead of one strided call (see strided_pointwise_is_faulty).
  bool subsamples_for_weight_grad() const { return subsample_for_weight_grad_; }

 private:
  torch::Tensor convolve(const torch::Tensor& x);  // the convolution alone, unfolded

  torch::nn::Conv2d conv_;
  torch::nn::BatchNorm2d bn_;
  int64_t stride_, padding_;
  torch::Tensor weight_, bias_;  // folded
  TensorStamp stamp_;            // of the five tensors the folded weights were made from
  int64_t folds_ = 0;
  bool subsample_for_weight_grad_ = false;
};

// oneDNN 2.6.3 (Debian's libdnnl2, which LibTorch 1.13 calls for channels-last convolutions)
// writes past the end of its scratchpad in the backward-weights pass of a 1x1 convolution with
// stride > 1 on a channels-last input with fewer input channels than its channel block (16 on
// AVX-512, 8 on AVX2): its "reduce to unit stride" copy of the input is booked at `in_channels`
// floats a pixel but addressed at the block's 16 (jit_avx512_common_1x1_convolution.cpp, `rp.ws
// = ... + sp * jcp.ic_block`). The heap is corrupted (docs/reliability.md has the reproduction
// and the measured overrun). True for the shapes that reach it on either ISA.
bool strided_pointwise_is_faulty(int64_t in_channels, int64_t kernel, int64_t stride);

class BasicBlockImpl : public torch::nn::Module {
 public:
  BasicBlockImpl(int64_t in_channels, int64_t out_channels, int64_t stride);
  torch::Tensor forward(const torch::Tensor& x);  // [K, in, H, W] -> [K, out, H/stride, W/stride]
  int64_t folds() const;
  // conv1+bn1, conv2+bn2 and, when the block changes shape, the downsample (nullptr otherwise).
  ConvBn& conv_bn1() { return conv_bn_[0]; }
  ConvBn& conv_bn2() { return conv_bn_[1]; }
  ConvBn* downsample() { return conv_bn_.size() > 2 ? &conv_bn_[2] : nullptr; }

 private:
  torch::nn::Conv2d conv1_{nullptr}, conv2_{nullptr};
  torch::nn::BatchNorm2d bn1_{nullptr}, bn2_{nullptr};
  torch::nn::Sequential downsample_{nullptr};  // conv 1x1 + BatchNorm (torchvision's names .0 / .1)
  std::vector<ConvBn> conv_bn_;                // conv1+bn1, conv2+bn2[, downsample]
};
TORCH_MODULE(BasicBlock);

class ResNet18BackboneImpl : public torch::nn::Module {
 public:
  // width: stage-1 channels (64 = torchvision); output channels = 8 * width.
  explicit ResNet18BackboneImpl(int64_t width);
  // images: [K, 3, S, S] -> layer4 features [K, 8 * width, S/32, S/32] (memory format kept).
  torch::Tensor forward(const torch::Tensor& images);
  int64_t out_channels() const { return 8 * width_; }
  // Convolutions whose eval-mode BatchNorm folding was (re)computed so far (20 per weight change).
  int64_t folds() const;
  // The graph as the int8 backbone (model/int8_backbone.h) walks it: conv1+bn1, then the 8
  // basic blocks of layer1..layer4 in order.
  ConvBn& stem() { return *stem_; }
  std::vector<BasicBlockImpl*> blocks() const;

 private:
  int64_t width_;
  std::unique_ptr<ConvBn> stem_;  // conv1 + bn1
  torch::nn::Conv2d conv1_{nullptr};
  torch::nn::BatchNorm2d bn1_{nullptr};
  torch::nn::Sequential layer1_{nullptr}, layer2_{nullptr}, layer3_{nullptr}, layer4_{nullptr};
};
TORCH_MODULE(ResNet18Backbone);

}  // namespace toi::model
