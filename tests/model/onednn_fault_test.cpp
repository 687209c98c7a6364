// The oneDNN fault the backbones route around (model/backbone.h, strided_pointwise_is_faulty):
// oneDNN 2.6.3's 1x1 backward-weights convolution on a channels-last input with stride 2 writes
// past the scratchpad it books when the input has fewer channels than its block. Measured here
// by running the primitive itself on a user scratchpad followed by guard bytes; then the
// workaround's gradients against the plain strided convolution in NCHW (another oneDNN kernel),
// and the fine-tuned tiny backbone at the shapes of the report (batch 3, channels-last, 2 threads),
// which aborted with "double free or corruption" before the workaround.
#include <gtest/gtest.h>
#include <oneapi/dnnl/dnnl.hpp>
#include <torch/torch.h>

#include <vector>

#include "model/backbone.h"

namespace toi::model {
namespace {

// Channels-last weights, as ImportanceNet keeps its backbones (config model.channels_last).
void to_channels_last(torch::nn::Module& m) {
  torch::NoGradGuard no_grad;
  for (auto& p : m.parameters())
    if (p.dim() == 4) p.set_data(p.contiguous(at::MemoryFormat::ChannelsLast));
}

struct Shape {
  int64_t batch, in, out, size, stride;
};

// Bytes the backward-weights primitive of a 1x1 convolution writes past the end of its scratchpad
// (0 when it keeps inside), on the ISA oneDNN picks here (ONEDNN_MAX_CPU_ISA caps it).
size_t scratchpad_overrun(const Shape& s) {
  using dnnl::memory;
  dnnl::engine engine(dnnl::engine::kind::cpu, 0);
  dnnl::stream stream(engine);
  const int64_t out_size = (s.size - 1) / s.stride + 1;
  const auto f32 = memory::data_type::f32;
  const memory::desc src({s.batch, s.in, s.size, s.size}, f32, memory::format_tag::nhwc);
  const memory::desc dst({s.batch, s.out, out_size, out_size}, f32, memory::format_tag::nhwc);
  const memory::desc wei({s.out, s.in, 1, 1}, f32, memory::format_tag::any);
  const memory::dims strides = {s.stride, s.stride}, pad = {0, 0};
  dnnl::primitive_attr attr;
  attr.set_scratchpad_mode(dnnl::scratchpad_mode::user);
  const dnnl::convolution_forward::primitive_desc forward(
      {dnnl::prop_kind::forward_training, dnnl::algorithm::convolution_direct, src, wei, dst, strides, pad, pad},
      attr, engine);
  const dnnl::convolution_backward_weights::primitive_desc backward(
      {dnnl::algorithm::convolution_direct, src, wei, dst, strides, pad, pad}, attr, engine, forward);
  const size_t booked = backward.scratchpad_desc().get_size();
  constexpr unsigned char kGuard = 0xAB;
  std::vector<unsigned char> scratch(booked + (1 << 20), kGuard);
  std::vector<float> x(src.get_size() / sizeof(float), 1.0f), dy(dst.get_size() / sizeof(float), 1.0f);
  memory x_mem(src, engine, x.data()), dy_mem(dst, engine, dy.data()), dw_mem(backward.diff_weights_desc(), engine);
  memory scratch_mem(backward.scratchpad_desc(), engine, scratch.data());
  dnnl::convolution_backward_weights(backward).execute(
      stream, {{DNNL_ARG_SRC, x_mem}, {DNNL_ARG_DIFF_DST, dy_mem}, {DNNL_ARG_DIFF_WEIGHTS, dw_mem},
               {DNNL_ARG_SCRATCHPAD, scratch_mem}});
  stream.wait();
  size_t overrun = 0;
  for (size_t i = booked; i < scratch.size(); ++i)
    if (scratch[i] != kGuard) overrun = i + 1 - booked;
  return overrun;
}

// Every shape on which oneDNN overruns is one the backbones route around (the other direction
// is not required: the rule is ISA-independent, and AVX2's block is 8). The report's shape
// (batch 3, 8 -> 16 channels, 16 x 16, stride 2) and those of the sweep that found the fault.
TEST(OneDnnFault, EveryShapeThatOverrunsTheScratchpadIsRoutedAround) {
  at::set_num_threads(2);
  int overrunning = 0;
  std::vector<Shape> shapes;
  for (int64_t batch : {1, 2, 3, 5, 8})
    for (int64_t in : {4, 8, 15, 16, 24, 64})
      for (int64_t stride : {1, 2}) shapes.push_back({batch, in, 2 * in, 16, stride});
  shapes.push_back({3, 8, 16, 32, 2});
  shapes.push_back({3, 64, 128, 56, 2});  // layer2's downsample at paper width and size
  for (const Shape& s : shapes) {
    const size_t overrun = scratchpad_overrun(s);
    if (overrun == 0) continue;
    ++overrunning;
    EXPECT_TRUE(strided_pointwise_is_faulty(s.in, 1, s.stride))
        << "oneDNN wrote " << overrun << " bytes past its scratchpad at batch " << s.batch << ", " << s.in
        << " -> " << s.out << " channels, " << s.size << " px, stride " << s.stride
        << ", and the backbones do not route around that shape";
  }
  std::printf("[ oneDNN   ] %d of %zu shapes overran the scratchpad on this CPU (%s)\n", overrunning,
              shapes.size(), overrunning ? "the fault is present: the workaround is needed" : "none here");
}

// The workaround computes what the strided convolution computes: output, input gradient and
// weight gradient, against the NCHW strided convolution (oneDNN's GEMM kernel, not the faulty one).
TEST(OneDnnFault, SubsampledConvolutionHasTheGradientsOfTheStridedOne) {
  torch::manual_seed(3);
  at::set_num_threads(2);
  for (int64_t size : {15, 16, 32}) {
    torch::nn::Conv2d conv(torch::nn::Conv2dOptions(8, 16, 1).stride(2).bias(false));
    torch::nn::BatchNorm2d bn(16);
    to_channels_last(*conv);
    ConvBn convbn(conv, bn, 2, 0);
    ASSERT_TRUE(convbn.subsamples_for_weight_grad());
    const torch::Tensor x0 = torch::randn({3, 8, size, size});
    const torch::Tensor g = torch::randn({3, 16, (size + 1) / 2, (size + 1) / 2});

    torch::Tensor x = x0.contiguous(at::MemoryFormat::ChannelsLast).requires_grad_();
    const torch::Tensor y = convbn.forward(x);
    y.backward(g);
    const torch::Tensor dw = conv->weight.grad().clone(), dx = x.grad().clone();

    conv->weight.mutable_grad().zero_();
    torch::Tensor xr = x0.clone().requires_grad_();
    const int64_t stride = 2, padding = 0;
    const torch::Tensor yr = bn->forward(torch::conv2d(xr, conv->weight.contiguous(), torch::Tensor(), stride, padding));
    yr.backward(g);
    EXPECT_LT((y - yr).abs().max().item<double>(), 1e-5) << size;
    EXPECT_LT((dx - xr.grad()).abs().max().item<double>(), 1e-5) << size;
    EXPECT_LT((dw - conv->weight.grad()).abs().max().item<double>(), 1e-4) << size;
  }
  // Not routed around: wide inputs, stride 1, 3x3 kernels, and any convolution without a
  // weight gradient (frozen backbones, inference).
  EXPECT_FALSE(strided_pointwise_is_faulty(16, 1, 2));
  EXPECT_FALSE(strided_pointwise_is_faulty(8, 1, 1));
  EXPECT_FALSE(strided_pointwise_is_faulty(8, 3, 2));
}

// The report's case: the tiny backbone (width 8, 64 x 64) fine-tuned on batches of 3
// channels-last images on 2 threads. Before the workaround this aborted within a few iterations.
TEST(OneDnnFault, TinyBackboneFineTunesOnOddChannelsLastBatches) {
  torch::manual_seed(5);
  at::set_num_threads(2);
  ResNet18Backbone bb(8);
  to_channels_last(*bb);
  bb->train();
  for (int it = 0; it < 60; ++it) {
    const int64_t batch = 1 + 2 * (it % 4);  // 1, 3, 5, 7
    const torch::Tensor x = torch::rand({batch, 3, 64, 64}).contiguous(at::MemoryFormat::ChannelsLast);
    bb->zero_grad();
    bb->forward(x).sum().backward();
  }
  for (const auto& p : bb->parameters()) ASSERT_TRUE(p.grad().defined() && p.grad().isfinite().all().item<bool>());
}

}  // namespace
}  // namespace toi::model
