#pragma once
// The ResNet18 backbone in int8 (model.precision int8): LibTorch's quantized convolutions on the
// ONEDNN engine (Debian's LibTorch has no FBGEMM; QNNPACK is slower than fp32 on x86).
//
//   weights       per output channel symmetric s8 of the BatchNorm-folded fp32 weights
//                 (scale = max |w_c| / 127), fp32 bias
//   activations   u8 per tensor, from ranges recorded over calibration images (`toi calibrate`):
//                 [0, hi] after a ReLU (zero point 0), [lo, hi] otherwise (an asymmetric zero
//                 point); 255 levels, or 127 where the CPU has no VNNI: without it oneDNN
//                 multiplies u8 x s8 pairs with vpmaddubsw, whose 16-bit sums saturate above 7 bits
//
// The graph has 29 quantisation points, in this order: the normalised input, the stem
// (conv1+bn1+ReLU; the max-pool keeps its scale), then per basic block conv1+ReLU, conv2,
// the downsample when the block has one (3 of 8), and the block output (add + ReLU).
// Notation: K images, S = input size, C = 8 * width, h = w = S / 32.
#include <torch/torch.h>

#include <array>
#include <memory>
#include <vector>

#include "model/backbone.h"

namespace toi::model {

// The range [lo, hi] of the fp32 activations at one quantisation point.
struct ActivationRange {
  float lo = 0, hi = 0;
  void include(const torch::Tensor& x);  // widens the range to x's min and max
};

// The ranges at a backbone's quantisation points, in graph order (29 for ResNet18).
using BackboneRanges = std::vector<ActivationRange>;

// Widens `ranges` (empty, or one per point) by the activations of `normalised` images
// [K, 3, S, S] (ImageNet-normalised, as the backbone sees them) through the fp32 folded graph.
void record_ranges(ResNet18BackboneImpl& backbone, const torch::Tensor& normalised, BackboneRanges& ranges);

// Whether oneDNN multiplies u8 x s8 in 32 bits here (AVX512-VNNI, AVX-VNNI, AMX; capped by
// ONEDNN_MAX_CPU_ISA when set): without it activations must stay within 7 bits.
bool int8_full_range();

// Throws toi::Error when this LibTorch has no ONEDNN quantized engine; selects it otherwise.
void use_onednn_qengine();
bool onednn_qengine_available();

// images [K, C, S, S] fp32 (contiguous or channels-last), clamped to [lo, hi] and quantised to u8
// per tensor, channels-last, in one pass: equal to the bit to torch::quantize_per_tensor(
// images.clamp(lo, hi), scale, zero_point, kQUInt8) (tested). The backbones' input.
torch::Tensor quantise_input(const torch::Tensor& images, float lo, float hi, double scale, int64_t zero_point);

// A basic block's output, relu(y + identity) requantised to (scale, zero_point): y, identity u8
// per tensor, channels-last, of one shape. One AVX-512 pass where the CPU has it, with the
// arithmetic of LibTorch's vectorised quantized::add_relu (equal to the bit, tested); LibTorch's
// op elsewhere.
torch::Tensor residual_add_relu(const torch::Tensor& y, const torch::Tensor& identity, double scale, int64_t zero_point);
// The stem's 3 x 3, stride 2, padding 1 max pool of u8 channels-last maps [K, C, H, W] ->
// [K, C, (H + 1) / 2, (W + 1) / 2]: one AVX-512 pass where the CPU has it; equal to LibTorch's
// quantized max pool (tested).
torch::Tensor max_pool_stem(const torch::Tensor& q);
// u8 channels-last maps [K, C, h, w] -> fp32 [K, C, h, w] contiguous, in one pass: equal to the
// bit to q.dequantize().contiguous() (tested). The backbones' output.
torch::Tensor dequantise_to_planes(const torch::Tensor& q);
// The normalised value of each 8-bit level of each RGB channel, [channel][level]: what an
// 8-bit image's pixel becomes before a backbone (ImportanceNetImpl::level_values).
using LevelValues = std::array<std::array<float, 256>, 3>;
class Int8Backbone {
 public:
  // Quantises the backbone's current eval-mode folded weights. ranges: one per point (29);
  // full_range: 255 activation levels (CPUs with VNNI) or 127.
  Int8Backbone(ResNet18BackboneImpl& backbone, const BackboneRanges& ranges, bool full_range);
  ~Int8Backbone();
  Int8Backbone(const Int8Backbone&) = delete;
  Int8Backbone& operator=(const Int8Backbone&) = delete;

  // normalised: [K, 3, S, S] fp32 (channels-last or not) -> layer4 maps [K, C, h, w] fp32.
  torch::Tensor forward(const torch::Tensor& normalised) const;
  // rgb: u8 [K, S, S, 3] (8-bit RGB images, rows of interleaved channels, contiguous), whose
  // levels normalise to `levels` -> the maps forward() gives for those normalised images, equal
  // to the bit (tested): a pixel's quantised input is a table entry, and the image's bytes are
  // already in the channels-last order of the quantised input, so conversion, normalisation,
  // layout and quantisation become one lookup a byte.
  torch::Tensor forward_rgb(const torch::Tensor& rgb, const LevelValues& levels) const;
  bool full_range() const { return full_range_; }

 private:
  torch::Tensor forward_quantised(torch::Tensor q) const;  // from the quantised input on
  struct Conv;  // a prepacked quantized convolution and its output quantisation
  struct Block;
  std::unique_ptr<Conv> stem_;
  std::vector<Block> blocks_;
  double input_scale_ = 1;
  float input_lo_ = 0, input_hi_ = 0;  // the calibrated input range (inputs are clamped to it)
  int64_t input_zero_point_ = 0;
  bool full_range_ = true;
};

// Operations per second of a 3x3 int8 convolution (128 -> 128 channels, 4 x 80 x 80, the shape
// of the fp32 machine rate) on the ONEDNN engine, best of 5 after a warm-up: the in-process rate
// the int8 backbones are held against. 0 when the engine is missing.
double measure_int8_conv_gops(bool full_range);

}  // namespace toi::model
