#include "model/int8_backbone.h"

#include <ATen/Parallel.h>
#include <ATen/core/dispatch/Dispatcher.h>
#include <ATen/native/quantized/PackedParams.h>
#include <immintrin.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <string>

#include "core/error.h"
#include "model/machine.h"

namespace toi::model {
namespace {

using Packed = c10::intrusive_ptr<ConvPackedParamsBase<2>>;
constexpr size_t kPoints = 29;  // input, stem, 8 blocks x (conv1, conv2, output), 3 downsamples

Packed prepack(const torch::Tensor& qweight, const torch::Tensor& bias, int64_t stride, int64_t padding) {
  static auto op = c10::Dispatcher::singleton()
                       .findSchemaOrThrow("quantized::conv2d_prepack", "")
                       .typed<Packed(at::Tensor, c10::optional<at::Tensor>, torch::List<int64_t>,
                                     torch::List<int64_t>, torch::List<int64_t>, int64_t)>();
  return op.call(qweight, bias, torch::List<int64_t>({stride, stride}), torch::List<int64_t>({padding, padding}),
                 torch::List<int64_t>({1, 1}), 1);
}

torch::Tensor libtorch_add_relu(const torch::Tensor& a, const torch::Tensor& b, double scale, int64_t zero_point) {
  static auto op = c10::Dispatcher::singleton()
                       .findSchemaOrThrow("quantized::add_relu", "")
                       .typed<at::Tensor(at::Tensor, at::Tensor, double, int64_t)>();
  return op.call(a, b, scale, zero_point);
}

// One u8 operand's dequantisation, v * scale + (-zero point x scale), in LibTorch's vectorised
// form (an FMA with the product taken first).
struct Dequantisation {
  float scale, shift;
  explicit Dequantisation(const torch::Tensor& q)
      : scale(static_cast<float>(q.q_scale())), shift(scale * -static_cast<float>(q.q_zero_point())) {}
};

#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
__attribute__((target("avx512f"))) inline __m512 widen(const uint8_t* p) {  // 16 u8 -> 16 floats
  return _mm512_cvtepi32_ps(_mm512_cvtepu8_epi32(_mm_loadu_si128(reinterpret_cast<const __m128i*>(p))));
}

// out[i] = clamp(zero point + round(max(a[i]' + b[i]', 0) x inv), 0, 255), a' and b' dequantised.
__attribute__((target("avx512f,avx512bw"))) void add_relu_avx512(const uint8_t* a, const uint8_t* b, int64_t begin,
                                                               int64_t end, Dequantisation da, Dequantisation db,
                                                               float inv, int32_t zero_point, uint8_t* out) {
  const __m512 sa = _mm512_set1_ps(da.scale), ha = _mm512_set1_ps(da.shift), sb = _mm512_set1_ps(db.scale),
               hb = _mm512_set1_ps(db.shift), vinv = _mm512_set1_ps(inv), zero = _mm512_setzero_ps(),
               big = _mm512_set1_ps(1e9f);
  const __m512i zp = _mm512_set1_epi32(zero_point), lo = _mm512_setzero_si512(), hi = _mm512_set1_epi32(255);
  int64_t i = begin;
  for (; i + 16 <= end; i += 16) {
    const __m512 sum = _mm512_add_ps(_mm512_fmadd_ps(sa, widen(a + i), ha), _mm512_fmadd_ps(sb, widen(b + i), hb));
    const __m512 scaled = _mm512_min_ps(_mm512_mul_ps(_mm512_max_ps(sum, zero), vinv), big);
    const __m512i q = _mm512_min_epi32(_mm512_max_epi32(_mm512_add_epi32(_mm512_cvtps_epi32(scaled), zp), lo), hi);
    _mm_storeu_si128(reinterpret_cast<__m128i*>(out + i), _mm512_cvtusepi32_epi8(q));
  }
  for (; i < end; ++i) {
    const float sum = std::fma(da.scale, a[i], da.shift) + std::fma(db.scale, b[i], db.shift);
    const float q = std::nearbyint(std::min(std::max(sum, 0.0f) * inv, 1e9f)) + static_cast<float>(zero_point);
    out[i] = static_cast<uint8_t>(std::clamp(q, 0.0f, 255.0f));
  }
}

// d(in[p x step]) for p < n.
__attribute__((target("avx512f,fma"))) void dequantise_strided(const uint8_t* in, int64_t step, int64_t n,
                                                              Dequantisation d, float* out) {
  for (int64_t p = 0; p < n; ++p) out[p] = std::fma(d.scale, static_cast<float>(in[p * step]), d.shift);
}

// One output row of a 3 x 3, stride 2, padding 1 max pool over u8 channels-last rows: in is the
// image [h, w, c], out its pooled row oy [ow, c]. Max over u8 starts at 0, the smallest level.
__attribute__((target("avx512f,avx512bw"))) void max_pool_row_avx512(const uint8_t* in, int64_t h, int64_t w,
                                                                   int64_t c, int64_t oy, int64_t ow, uint8_t* out) {
  const int64_t y0 = std::max<int64_t>(2 * oy - 1, 0), y1 = std::min<int64_t>(2 * oy + 1, h - 1);
  for (int64_t ox = 0; ox < ow; ++ox) {
    const int64_t x0 = std::max<int64_t>(2 * ox - 1, 0), x1 = std::min<int64_t>(2 * ox + 1, w - 1);
    for (int64_t ch = 0; ch < c; ch += 64) {
      const __mmask64 lanes = c - ch >= 64 ? ~__mmask64{0} : (__mmask64{1} << (c - ch)) - 1;
      __m512i m = _mm512_setzero_si512();
      for (int64_t y = y0; y <= y1; ++y)
        for (int64_t x = x0; x <= x1; ++x) m = _mm512_max_epu8(m, _mm512_maskz_loadu_epi8(lanes, in + (y * w + x) * c + ch));
      _mm512_mask_storeu_epi8(out + ox * c + ch, lanes, m);
    }
  }
}
#pragma GCC diagnostic pop

// The interval a range is quantised over: [0, hi] after a ReLU, else [min(lo, 0), max(hi, 0)].
std::pair<float, float> quantised_interval(const ActivationRange& r, bool relu) {
  return {relu ? 0.0f : std::min(0.0f, r.lo), std::max(0.0f, r.hi)};
}

// u8 scale and zero point of a range over its quantised interval.
std::pair<double, int64_t> quantisation(const ActivationRange& r, bool relu, int64_t levels) {
  const auto [lo_f, hi_f] = quantised_interval(r, relu);
  const double lo = lo_f, hi = hi_f;
  const double scale = std::max((hi - lo) / levels, 1e-8);
  return {scale, std::clamp<int64_t>(std::llround(-lo / scale), 0, levels)};
}

// Per output channel symmetric s8 of a folded weight [out, in, k, k].
torch::Tensor quantise_weight(const torch::Tensor& weight) {
  torch::Tensor w = weight.to(torch::kFloat).contiguous();
  torch::Tensor scales = (w.abs().amax({1, 2, 3}) / 127.0).clamp_min(1e-12).to(torch::kDouble);
  return torch::quantize_per_channel(w, scales, torch::zeros({w.size(0)}, torch::kLong), 0, torch::kQInt8);
}

torch::Tensor folded_conv(ConvBn& c, const torch::Tensor& x) {
  const auto [w, b] = c.folded();
  return torch::conv2d(x, w, b, c.stride(), c.padding());
}

// nearbyint(v) for |v| < 2^22 under the default rounding (to nearest, ties to even): adding and
// taking away 1.5 x 2^23 rounds v at the units. Plain float adds, so the compiler vectorises it.
inline float round_to_even(float v) {
  constexpr float kMagic = 12582912.0f;  // not folded away: the build has no -ffast-math
  return (v + kMagic) - kMagic;
}

// One row of n values, clamped to [lo, hi] and quantised as LibTorch's quantize_per_tensor does
// (zero point + nearbyint(value x (1 / scale)), within [0, 255]), every `step`-th byte of out.
void quantise_row(const float* in, int64_t n, float lo, float hi, float inv_scale, float zero_point, uint8_t* out,
                  int64_t step) {
  for (int64_t i = 0; i < n; ++i) {
    const float v = std::min(std::max(in[i], lo), hi);
    const float q = std::min(std::max(zero_point + round_to_even(v * inv_scale), 0.0f), 255.0f);
    out[i * step] = static_cast<uint8_t>(q);
  }
}

bool has_vnni_isa_cap() {  // only ISAs from AVX2_VNNI on multiply in 32 bits
  const std::string isa = onednn_isa_cap();
  return isa.empty() || isa.find("VNNI") != std::string::npos || isa.find("BF16") != std::string::npos ||
         isa.find("FP16") != std::string::npos || isa.find("AMX") != std::string::npos || isa == "ALL";
}

}  // namespace

// LibTorch's quantized::add_relu took 0.4 of a 5.6 ms backbone at 320 x 320, batch 1.
torch::Tensor residual_add_relu(const torch::Tensor& y, const torch::Tensor& identity, double scale, int64_t zero_point) {
  const auto format = at::MemoryFormat::ChannelsLast;
  if (!cpu_has_avx512bw() || !y.is_contiguous(format) || !identity.is_contiguous(format) || y.sizes() != identity.sizes())
    return libtorch_add_relu(y, identity, scale, zero_point);
  torch::Tensor out = at::_empty_affine_quantized(y.sizes(), y.options(), scale, zero_point, format);
  const auto* a = reinterpret_cast<const uint8_t*>(y.data_ptr<c10::quint8>());
  const auto* b = reinterpret_cast<const uint8_t*>(identity.data_ptr<c10::quint8>());
  auto* o = reinterpret_cast<uint8_t*>(out.data_ptr<c10::quint8>());
  const Dequantisation da(y), db(identity);
  const float inv = 1.0f / static_cast<float>(scale);
  at::parallel_for(0, y.numel(), 1 << 15, [&](int64_t begin, int64_t end) {
    add_relu_avx512(a, b, begin, end, da, db, inv, static_cast<int32_t>(zero_point), o);
  });
  return out;
}

// The stem's max pool (3 x 3, stride 2, padding 1) of u8 channels-last maps [K, C, H, W]: one
// AVX-512 pass where the CPU has it, LibTorch's quantized max pool elsewhere; max is exact, so the
// two are equal (tested).
torch::Tensor max_pool_stem(const torch::Tensor& q) {
  if (!cpu_has_avx512bw() || !q.is_contiguous(at::MemoryFormat::ChannelsLast) || q.dim() != 4)
    return torch::max_pool2d(q, {3, 3}, {2, 2}, {1, 1}, {1, 1});
  const int64_t k = q.size(0), c = q.size(1), h = q.size(2), w = q.size(3), oh = (h - 1) / 2 + 1,
                ow = (w - 1) / 2 + 1;
  torch::Tensor out = at::_empty_affine_quantized({k, c, oh, ow}, q.options(), q.q_scale(), q.q_zero_point(),
                                                  at::MemoryFormat::ChannelsLast);
  const auto* src = reinterpret_cast<const uint8_t*>(q.data_ptr<c10::quint8>());
  auto* dst = reinterpret_cast<uint8_t*>(out.data_ptr<c10::quint8>());
  at::parallel_for(0, k * oh, 4, [&](int64_t begin, int64_t end) {
    for (int64_t r = begin; r < end; ++r)  // r = image x oh + output row
      max_pool_row_avx512(src + (r / oh) * h * w * c, h, w, c, r % oh, ow, dst + r * ow * c);
  });
  return out;
}

// Instead of dequantize (0.15 ms at 512 x 10 x 10) and a channels-last-to-planes copy (0.15 ms).
torch::Tensor dequantise_to_planes(const torch::Tensor& q) {
  if (!cpu_has_avx512bw() || !q.is_contiguous(at::MemoryFormat::ChannelsLast) || q.dim() != 4) return q.dequantize().contiguous();
  const int64_t k = q.size(0), c = q.size(1), plane = q.size(2) * q.size(3);
  torch::Tensor out = torch::empty(q.sizes(), q.options().dtype(torch::kFloat));
  const auto* src = reinterpret_cast<const uint8_t*>(q.data_ptr<c10::quint8>());
  float* dst = out.data_ptr<float>();
  const Dequantisation d(q);
  at::parallel_for(0, k * c, 64, [&](int64_t begin, int64_t end) {
    for (int64_t kc = begin; kc < end; ++kc) {  // kc = image x C + channel
      dequantise_strided(src + (kc / c) * c * plane + kc % c, c, plane, d, dst + kc * plane);
    }
  });
  return out;
}
// LibTorch's clamp, channels-last copy and quantize_per_tensor (one scalar loop without FBGEMM)
// took 1.3 ms of a 6.8 ms backbone at 320 x 320 and batch 1.
torch::Tensor quantise_input(const torch::Tensor& images, float lo, float hi, double scale, int64_t zero_point) {
  torch::Tensor x = images.to(torch::kFloat);
  const bool planes = x.is_contiguous();  // NCHW: each channel's row is read apart
  if (!planes) x = x.contiguous(at::MemoryFormat::ChannelsLast);
  const int64_t k = x.size(0), c = x.size(1), h = x.size(2), w = x.size(3);
  torch::Tensor q = at::_empty_affine_quantized({k, c, h, w}, x.options().dtype(torch::kQUInt8), scale, zero_point,
                                                at::MemoryFormat::ChannelsLast);
  const float* src = x.data_ptr<float>();
  auto* dst = reinterpret_cast<uint8_t*>(q.data_ptr<c10::quint8>());
  const float inv_scale = 1.0f / static_cast<float>(scale), zp = static_cast<float>(zero_point);
  at::parallel_for(0, k * h, 16, [&](int64_t begin, int64_t end) {
    for (int64_t r = begin; r < end; ++r) {  // r = image x h + row
      uint8_t* out = dst + r * w * c;
      if (!planes) {
        quantise_row(src + r * w * c, w * c, lo, hi, inv_scale, zp, out, 1);
        continue;
      }
      const int64_t image = r / h, row = r % h;
      for (int64_t ch = 0; ch < c; ++ch)
        quantise_row(src + ((image * c + ch) * h + row) * w, w, lo, hi, inv_scale, zp, out + ch, c);
    }
  });
  return q;
}

void ActivationRange::include(const torch::Tensor& x) {
  const auto [mn, mx] = torch::aminmax(x);
  lo = std::min(lo, mn.item<float>());
  hi = std::max(hi, mx.item<float>());
}

void record_ranges(ResNet18BackboneImpl& backbone, const torch::Tensor& normalised, BackboneRanges& ranges) {
  torch::NoGradGuard no_grad;
  if (ranges.empty()) ranges.resize(kPoints);
  if (ranges.size() != kPoints)
    throw Error("record_ranges: expected " + std::to_string(kPoints) + " ranges, got " + std::to_string(ranges.size()));
  size_t i = 0;
  auto see = [&](const torch::Tensor& t) {
    ranges[i++].include(t);
    return t;
  };
  torch::Tensor x = see(normalised.to(torch::kFloat));
  x = see(folded_conv(backbone.stem(), x).relu_());
  x = torch::max_pool2d(x, 3, 2, 1);
  for (BasicBlockImpl* block : backbone.blocks()) {
    torch::Tensor a = see(folded_conv(block->conv_bn1(), x).relu_());
    torch::Tensor y = see(folded_conv(block->conv_bn2(), a));
    torch::Tensor identity = block->downsample() ? see(folded_conv(*block->downsample(), x)) : x;
    x = see((y + identity).relu_());
  }
}

bool int8_full_range() {
  return has_vnni_isa_cap() && (cpu_has_flag("avx512_vnni") || cpu_has_flag("avx_vnni") || cpu_has_flag("amx_int8"));
}

bool onednn_qengine_available() {
  const auto& engines = at::globalContext().supportedQEngines();
  return std::find(engines.begin(), engines.end(), at::QEngine::ONEDNN) != engines.end();
}

void use_onednn_qengine() {
  if (!onednn_qengine_available())
    throw Error("model.precision=int8: this LibTorch has no ONEDNN quantized engine (Debian's libtorch-dev 1.13 has)");
  if (at::globalContext().qEngine() != at::QEngine::ONEDNN) at::globalContext().setQEngine(at::QEngine::ONEDNN);
}

struct Int8Backbone::Conv {
  Packed packed;
  double scale = 1;
  int64_t zero_point = 0;
  bool relu = false;

  Conv(ConvBn& c, const ActivationRange& out, bool with_relu, int64_t levels) : relu(with_relu) {
    const auto [w, b] = c.folded();
    packed = prepack(quantise_weight(w), b.to(torch::kFloat).contiguous(), c.stride(), c.padding());
    std::tie(scale, zero_point) = quantisation(out, relu, levels);
  }
  torch::Tensor run(const torch::Tensor& q) const {
    return relu ? packed->apply_relu(q, scale, zero_point) : packed->apply(q, scale, zero_point);
  }
};

struct Int8Backbone::Block {
  std::unique_ptr<Conv> conv1, conv2, downsample;
  double scale = 1;  // of the block output (add + ReLU)
  int64_t zero_point = 0;
};

Int8Backbone::Int8Backbone(ResNet18BackboneImpl& backbone, const BackboneRanges& ranges, bool full_range)
    : full_range_(full_range) {
  if (ranges.size() != kPoints)
    throw Error("int8 backbone: expected " + std::to_string(kPoints) + " activation ranges, got " +
                std::to_string(ranges.size()) + " (recalibrate: `toi calibrate --run RUN`)");
  use_onednn_qengine();
  torch::NoGradGuard no_grad;
  const int64_t levels = full_range ? 255 : 127;
  size_t i = 0;
  std::tie(input_lo_, input_hi_) = quantised_interval(ranges[0], false);
  std::tie(input_scale_, input_zero_point_) = quantisation(ranges[i++], false, levels);
  stem_ = std::make_unique<Conv>(backbone.stem(), ranges[i++], true, levels);
  for (BasicBlockImpl* block : backbone.blocks()) {
    Block b;
    b.conv1 = std::make_unique<Conv>(block->conv_bn1(), ranges[i++], true, levels);
    b.conv2 = std::make_unique<Conv>(block->conv_bn2(), ranges[i++], false, levels);
    if (block->downsample()) b.downsample = std::make_unique<Conv>(*block->downsample(), ranges[i++], false, levels);
    std::tie(b.scale, b.zero_point) = quantisation(ranges[i++], true, levels);
    blocks_.push_back(std::move(b));
  }
}

Int8Backbone::~Int8Backbone() = default;

torch::Tensor Int8Backbone::forward(const torch::Tensor& normalised) const {
  torch::NoGradGuard no_grad;
  // Clamped to the calibrated range, so that no input level leaves the 7 bits of a CPU without VNNI.
  return forward_quantised(quantise_input(normalised, input_lo_, input_hi_, input_scale_, input_zero_point_));
}

torch::Tensor Int8Backbone::forward_rgb(const torch::Tensor& rgb, const LevelValues& levels) const {
  if (rgb.dim() != 4 || rgb.size(3) != 3 || rgb.scalar_type() != torch::kByte || !rgb.is_contiguous())
    throw Error("Int8Backbone::forward_rgb: expected u8 images [K, S, S, 3], contiguous");
  torch::NoGradGuard no_grad;
  std::array<std::array<uint8_t, 256>, 3> table;  // each level's quantised input, as quantise_input makes it
  const float inv_scale = 1.0f / static_cast<float>(input_scale_), zp = static_cast<float>(input_zero_point_);
  for (size_t c = 0; c < 3; ++c)
    quantise_row(levels[c].data(), 256, input_lo_, input_hi_, inv_scale, zp, table[c].data(), 1);
  const int64_t k = rgb.size(0), s = rgb.size(1), w = rgb.size(2);
  torch::Tensor q = at::_empty_affine_quantized({k, 3, s, w}, rgb.options().dtype(torch::kQUInt8), input_scale_,
                                                input_zero_point_, at::MemoryFormat::ChannelsLast);
  const uint8_t* src = rgb.data_ptr<uint8_t>();
  auto* dst = reinterpret_cast<uint8_t*>(q.data_ptr<c10::quint8>());
  at::parallel_for(0, k * s, 16, [&](int64_t begin, int64_t end) {  // rows of [K, S, W, 3] bytes, the same in both
    for (int64_t i = begin * w; i < end * w; ++i)
      for (int64_t c = 0; c < 3; ++c) dst[3 * i + c] = table[c][src[3 * i + c]];
  });
  return forward_quantised(std::move(q));
}

torch::Tensor Int8Backbone::forward_quantised(torch::Tensor q) const {
  torch::NoGradGuard no_grad;
  q = stem_->run(q);
  q = max_pool_stem(q);
  for (const Block& b : blocks_) {
    torch::Tensor y = b.conv2->run(b.conv1->run(q));
    torch::Tensor identity = b.downsample ? b.downsample->run(q) : q;
    q = residual_add_relu(y, identity, b.scale, b.zero_point);
  }
  return dequantise_to_planes(q);
}

double measure_int8_conv_gops(bool full_range) {
  try {
    use_onednn_qengine();
  } catch (const Error&) {
    return 0;
  }
  torch::NoGradGuard no_grad;
  constexpr int64_t batch = 4, channels = 128, size = 80;
  const int64_t levels = full_range ? 255 : 127;
  torch::Tensor x = torch::rand({batch, channels, size, size}).contiguous(at::MemoryFormat::ChannelsLast);
  torch::Tensor q = torch::quantize_per_tensor(x, 1.0 / levels, 0, torch::kQUInt8);
  Packed packed = prepack(quantise_weight(torch::randn({channels, channels, 3, 3})), torch::zeros({channels}), 1, 1);
  return best_gflops([&] { packed->apply_relu(q, 0.05, 0); }, 2.0 * batch * channels * channels * 9 * size * size);
}

}  // namespace toi::model
