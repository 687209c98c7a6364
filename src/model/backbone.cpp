#include "model/backbone.h"

namespace toi::model {
namespace {

torch::nn::Conv2d conv(int64_t in, int64_t out, int64_t kernel, int64_t stride, int64_t padding) {
  return torch::nn::Conv2d(
      torch::nn::Conv2dOptions(in, out, kernel).stride(stride).padding(padding).bias(false));
}

// torchvision's init: kaiming normal (fan_out, relu) for convolutions, BN weight 1 / bias 0.
void init_like_torchvision(torch::nn::Module& module) {
  torch::NoGradGuard no_grad;
  for (auto& m : module.modules(/*include_self=*/false)) {
    if (auto* c = m->as<torch::nn::Conv2d>()) {
      torch::nn::init::kaiming_normal_(c->weight, 0.0, torch::kFanOut, torch::kReLU);
    } else if (auto* b = m->as<torch::nn::BatchNorm2d>()) {
      torch::nn::init::ones_(b->weight);
      torch::nn::init::zeros_(b->bias);
    }
  }
}

}  // namespace

bool strided_pointwise_is_faulty(int64_t in_channels, int64_t kernel, int64_t stride) {
  constexpr int64_t kWidestChannelBlock = 16;  // AVX-512's; AVX2's 8 is covered by it
  return kernel == 1 && stride > 1 && in_channels < kWidestChannelBlock;
}

ConvBn::ConvBn(torch::nn::Conv2d conv, torch::nn::BatchNorm2d bn, int64_t stride, int64_t padding)
    : conv_(std::move(conv)), bn_(std::move(bn)), stride_(stride), padding_(padding) {
  const auto& o = conv_->options;
  subsample_for_weight_grad_ =
      padding == 0 && strided_pointwise_is_faulty(o.in_channels(), (*o.kernel_size())[0], stride);
}

torch::Tensor ConvBn::convolve(const torch::Tensor& x) {
  if (!subsample_for_weight_grad_ || !torch::GradMode::is_enabled() || !conv_->weight.requires_grad())
    return conv_->forward(x);
  // A strided 1x1 convolution is the stride-1 one of the input's every stride-th pixel: the same
  // products and sums, but oneDNN then needs no unit-stride copy of its own (the faulty one).
  using torch::indexing::None;
  using torch::indexing::Slice;
  torch::Tensor picked = x.index({Slice(), Slice(), Slice(None, None, stride_), Slice(None, None, stride_)})
                             .contiguous(x.suggest_memory_format());  // [K, in, H/stride, W/stride]
  const int64_t unit_stride = 1, no_padding = 0;
  return torch::conv2d(picked, conv_->weight, torch::Tensor(), unit_stride, no_padding);
}

torch::Tensor ConvBn::forward(const torch::Tensor& x) {
  if (bn_->is_training() || torch::GradMode::is_enabled()) return bn_->forward(convolve(x));
  const auto [weight, bias] = folded();
  return torch::conv2d(x, weight, bias, stride_, padding_);
}

std::pair<torch::Tensor, torch::Tensor> ConvBn::folded() {
  torch::NoGradGuard no_grad;
  TensorStamp stamp =
      tensor_stamp({&conv_->weight, &bn_->weight, &bn_->bias, &bn_->running_mean, &bn_->running_var});
  if (!weight_.defined() || stamp != stamp_) {
    // BN(conv(x)) = conv(x) * s + (beta - mean * s) with s = gamma / sqrt(var + eps), in fp32.
    const torch::Tensor& w = conv_->weight;
    torch::Tensor s = bn_->weight.to(torch::kFloat) * (bn_->running_var.to(torch::kFloat) + bn_->options.eps()).rsqrt();
    weight_ = (w.to(torch::kFloat) * s.view({-1, 1, 1, 1})).to(w.scalar_type()).contiguous(w.suggest_memory_format());
    bias_ = (bn_->bias.to(torch::kFloat) - bn_->running_mean.to(torch::kFloat) * s).to(w.scalar_type());
    stamp_ = std::move(stamp);
    ++folds_;
  }
  return {weight_, bias_};
}

BasicBlockImpl::BasicBlockImpl(int64_t in_channels, int64_t out_channels, int64_t stride)
    : conv1_(register_module("conv1", conv(in_channels, out_channels, 3, stride, 1))),
      conv2_(register_module("conv2", conv(out_channels, out_channels, 3, 1, 1))),
      bn1_(register_module("bn1", torch::nn::BatchNorm2d(out_channels))),
      bn2_(register_module("bn2", torch::nn::BatchNorm2d(out_channels))) {
  conv_bn_.emplace_back(conv1_, bn1_, stride, 1);
  conv_bn_.emplace_back(conv2_, bn2_, 1, 1);
  if (stride != 1 || in_channels != out_channels) {
    torch::nn::Conv2d down_conv = conv(in_channels, out_channels, 1, stride, 0);
    torch::nn::BatchNorm2d down_bn(out_channels);
    downsample_ = register_module("downsample", torch::nn::Sequential(down_conv, down_bn));
    conv_bn_.emplace_back(down_conv, down_bn, stride, 0);
  }
}

torch::Tensor BasicBlockImpl::forward(const torch::Tensor& x) {
  // In place, as torchvision's ReLU(inplace=True) and `out += identity`: the BatchNorm / conv
  // outputs are not needed by any backward, and it saves two fresh activation maps a block.
  torch::Tensor out = conv_bn_[0].forward(x).relu_();
  out = conv_bn_[1].forward(out);
  out += downsample_ ? conv_bn_[2].forward(x) : x;
  return out.relu_();
}

int64_t BasicBlockImpl::folds() const {
  int64_t n = 0;
  for (const auto& c : conv_bn_) n += c.folds();
  return n;
}

ResNet18BackboneImpl::ResNet18BackboneImpl(int64_t width) : width_(width) {
  conv1_ = register_module("conv1", conv(3, width, 7, 2, 3));
  bn1_ = register_module("bn1", torch::nn::BatchNorm2d(width));
  auto stage = [&](int64_t in, int64_t out, int64_t stride) {
    return torch::nn::Sequential(BasicBlock(in, out, stride), BasicBlock(out, out, 1));
  };
  layer1_ = register_module("layer1", stage(width, width, 1));
  layer2_ = register_module("layer2", stage(width, 2 * width, 2));
  layer3_ = register_module("layer3", stage(2 * width, 4 * width, 2));
  layer4_ = register_module("layer4", stage(4 * width, 8 * width, 2));
  init_like_torchvision(*this);
  stem_ = std::make_unique<ConvBn>(conv1_, bn1_, 2, 3);
}

torch::Tensor ResNet18BackboneImpl::forward(const torch::Tensor& images) {
  torch::Tensor x = stem_->forward(images).relu_();
  x = torch::max_pool2d(x, /*kernel_size=*/3, /*stride=*/2, /*padding=*/1);
  x = layer1_->forward(x);
  x = layer2_->forward(x);
  x = layer3_->forward(x);
  return layer4_->forward(x);
}

std::vector<BasicBlockImpl*> ResNet18BackboneImpl::blocks() const {
  std::vector<BasicBlockImpl*> out;
  for (const auto& stage : {layer1_, layer2_, layer3_, layer4_})
    for (const auto& block : stage->children()) out.push_back(std::dynamic_pointer_cast<BasicBlockImpl>(block).get());
  return out;
}

int64_t ResNet18BackboneImpl::folds() const {
  int64_t n = stem_->folds();
  for (const auto& stage : {layer1_, layer2_, layer3_, layer4_})
    for (const auto& block : stage->children()) n += std::dynamic_pointer_cast<BasicBlockImpl>(block)->folds();
  return n;
}

}  // namespace toi::model
