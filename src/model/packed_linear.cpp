#include "model/packed_linear.h"

#include <ATen/Parallel.h>
#include <immintrin.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <mutex>
#include <unordered_map>
#include <utility>
#include <vector>

#include "core/error.h"
#include "model/few_row_int8.h"
#include "model/int8_backbone.h"
#include "model/machine.h"
#include "model/onednn_engine.h"
#include "model/onednn_gemm.h"

namespace toi::model {

using dnnl::memory;

const char* linear_precision_name(LinearPrecision p) {
  switch (p) {
    case LinearPrecision::kBf16: return "bf16";
    case LinearPrecision::kInt8: return "int8";
    default: return "fp32";
  }
}

bool few_row_int8_applies(int64_t rows) {
  return rows <= kFewRows && int8_full_range() && few_row_int8_available();
}

LinearPrecision memory_bound_precision(LinearPrecision wanted) {
  if (wanted != LinearPrecision::kInt8 || few_row_int8_applies(1)) return wanted;
  return cpu_has_native_bf16() ? LinearPrecision::kBf16 : LinearPrecision::kInt8;
}

namespace {

// GCC 12 warns of its own intrinsics' undefined pass-through operands inlined under a target
// attribute (the undefined lanes it leaves on purpose): a false positive, silenced for these two only.
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wuninitialized"
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
// min and max of x[begin, end), and u8 = clamp(round(x * inv) + zero, 0, levels) of it (round
// half to even, as LibTorch's round), in AVX-512 (the build has no -march: these carry their own
// target and are called only where the CPU has it; the callers thread them).
__attribute__((target("avx512f,avx512bw"))) void min_max_avx512(const float* x, int64_t begin, int64_t end, float& lo,
                                                              float& hi) {
  __m512 mn = _mm512_set1_ps(x[begin]), mx = mn;
  int64_t i = begin;
  for (; i + 16 <= end; i += 16) {
    const __m512 v = _mm512_loadu_ps(x + i);
    mn = _mm512_min_ps(mn, v);
    mx = _mm512_max_ps(mx, v);
  }
  lo = _mm512_reduce_min_ps(mn);
  hi = _mm512_reduce_max_ps(mx);
  for (; i < end; ++i) lo = std::min(lo, x[i]), hi = std::max(hi, x[i]);
}

__attribute__((target("avx512f,avx512bw"))) void quantise_avx512(const float* x, int64_t begin, int64_t end, float inv,
                                                               float zero, float levels, uint8_t* out) {
  const __m512 vinv = _mm512_set1_ps(inv), vzero = _mm512_set1_ps(zero), vtop = _mm512_set1_ps(levels),
               vbottom = _mm512_setzero_ps();
  int64_t i = begin;
  for (; i + 16 <= end; i += 16) {
    __m512 v = _mm512_roundscale_ps(_mm512_mul_ps(_mm512_loadu_ps(x + i), vinv), _MM_FROUND_TO_NEAREST_INT | _MM_FROUND_NO_EXC);
    v = _mm512_min_ps(_mm512_max_ps(_mm512_add_ps(v, vzero), vbottom), vtop);
    _mm_storeu_si128(reinterpret_cast<__m128i*>(out + i), _mm512_cvtusepi32_epi8(_mm512_cvtps_epi32(v)));
  }
  for (; i < end; ++i) out[i] = static_cast<uint8_t>(std::clamp(std::nearbyint(x[i] * inv) + zero, 0.0f, levels));
}
#pragma GCC diagnostic pop

constexpr int64_t kQuantiseGrain = 1 << 16;  // values a thread takes at least

void min_max(const float* x, int64_t n, float& lo, float& hi) {
  std::mutex mutex;
  lo = hi = x[0];
  at::parallel_for(0, n, kQuantiseGrain, [&](int64_t begin, int64_t end) {
    float a = 0, b = 0;
    min_max_avx512(x, begin, end, a, b);
    std::lock_guard<std::mutex> lock(mutex);
    lo = std::min(lo, a);
    hi = std::max(hi, b);
  });
}

}  // namespace

QuantisedActivations quantise_activations(const torch::Tensor& x, bool full_range) {
  // AVX-512: one pass for the range, one to quantise. Elsewhere LibTorch's vectorised, threaded
  // ops (plain loops here compile to scalar code: 2.3 ms for a million values against 0.3).
  const torch::Tensor in = x.to(torch::kFloat).contiguous();
  const bool fused = cpu_has_avx512bw() && in.numel() > 0;
  QuantisedActivations q;
  float lo = 0.0f, hi = 0.0f;
  if (fused) {
    min_max(in.data_ptr<float>(), in.numel(), lo, hi);
  } else if (in.numel() > 0) {
    const auto [mn, mx] = torch::aminmax(in);
    lo = mn.item<float>();
    hi = mx.item<float>();
  }
  const float levels = full_range ? 255.0f : 127.0f;
  const bool unsigned_range = lo >= 0.0f;
  q.zero = unsigned_range ? 0 : static_cast<int>(levels + 1) / 2;  // 128 or 64
  const float top = unsigned_range ? hi : std::max(-lo, hi);
  const float steps = unsigned_range ? levels : static_cast<float>(q.zero - 1);  // 255 / 127, or 127 / 63 a side
  q.scale = top > 0.0f ? top / steps : 1.0f;
  if (!fused) {
    q.values = in.mul(1.0f / q.scale).round_().add_(q.zero).clamp_(0.0f, levels).to(torch::kByte).contiguous();
    return q;
  }
  q.values = torch::empty(in.sizes(), torch::kByte);
  const float* src = in.data_ptr<float>();
  uint8_t* dst = q.values.data_ptr<uint8_t>();
  const float inv = 1.0f / q.scale, zero = static_cast<float>(q.zero);
  at::parallel_for(0, in.numel(), kQuantiseGrain,
                   [&](int64_t begin, int64_t end) { quantise_avx512(src, begin, end, inv, zero, levels, dst); });
  return q;
}

// ---- PackedLinear ----

struct PackedLinear::State {
  // kFp32: one matmul primitive with a runtime row count.
  dnnl::matmul matmul;
  memory fp32_weights;  // [K, N] in the primitive's layout
  memory::desc bias_md;
  torch::Tensor bias;   // [1, N] fp32 (zeros when none was given)

  // kBf16 / kInt8: inner-product primitives per row count, built when first asked.
  // Primitives of different row counts mostly share one weight layout: each layout is stored once.
  struct Product {
    dnnl::inner_product_forward primitive;
    const memory* weights = nullptr;  // in the primitive's layout
  };
  torch::Tensor plain;         // [N, K] bf16 or s8: what each layout is reordered from
  torch::Tensor weight_scale;  // [N] fp32 (kInt8): max |w_n| / 127
  torch::Tensor weight_sum;    // [N] fp32 (kInt8): the sum of each row of the s8 weights
  std::map<int64_t, Product> products;  // per row count
  std::vector<std::unique_ptr<memory>> layouts;
  std::unique_ptr<FewRowWeights> few_rows;  // kInt8 calls of at most kFewRows rows with VNNI
  std::mutex mutex;
};

PackedLinear::PackedLinear(const torch::Tensor& weight, const torch::Tensor& bias, LinearPrecision precision)
    : state_(std::make_unique<State>()), precision_(precision) {
  if (weight.dim() != 2 || (bias.defined() && (bias.dim() != 1 || bias.size(0) != weight.size(0))))
    throw Error("PackedLinear: expected weight [N, K] and bias [N] (or none)");
  out_ = weight.size(0);
  in_ = weight.size(1);
  torch::NoGradGuard no_grad;
  state_->bias = (bias.defined() ? bias.detach().to(torch::kFloat) : torch::zeros({out_})).contiguous().view({1, out_}).clone();
  const torch::Tensor w = weight.detach().to(torch::kFloat).contiguous();  // [N, K]
  if (precision == LinearPrecision::kBf16) {
    state_->plain = w.to(torch::kBFloat16).contiguous();
    return;
  }
  if (precision == LinearPrecision::kInt8) {
    state_->weight_scale = w.abs().amax(1).clamp_min(1e-30).div(127.0).contiguous();  // [N]
    state_->plain = w.div(state_->weight_scale.unsqueeze(1)).round().clamp(-127, 127).to(torch::kChar).contiguous();
    state_->weight_sum = state_->plain.to(torch::kFloat).sum(1).contiguous();
    return;
  }
  const memory::dim runtime = DNNL_RUNTIME_DIM_VAL;
  const memory::desc src({runtime, in_}, memory::data_type::f32, memory::format_tag::ab);
  const memory::desc dst({runtime, out_}, memory::data_type::f32, memory::format_tag::ab);
  state_->bias_md = memory::desc({1, out_}, memory::data_type::f32, memory::format_tag::ab);
  const memory::desc any_weights({in_, out_}, memory::data_type::f32, memory::format_tag::any);
  const dnnl::matmul::primitive_desc pd(dnnl::matmul::desc(src, any_weights, state_->bias_md, dst), onednn_engine());
  state_->matmul = dnnl::matmul(pd);
  memory plain({{in_, out_}, memory::data_type::f32, memory::format_tag::ba}, onednn_engine(), w.data_ptr());  // [N, K] = [K, N] "ba"
  state_->fp32_weights = memory(pd.weights_desc(), onednn_engine());
  dnnl::stream stream(onednn_engine());
  dnnl::reorder(plain, state_->fp32_weights).execute(stream, plain, state_->fp32_weights);
  stream.wait();
}

PackedLinear::~PackedLinear() = default;

namespace {

// The inner product of `rows` rows of `src_type` activations; its weights are one of `layouts`
// (reordered from `plain` when the primitive wants a layout not there yet).
template <typename Product>
Product make_product(const torch::Tensor& plain, std::vector<std::unique_ptr<memory>>& layouts, int64_t rows,
                     int64_t in, int64_t out, memory::data_type src_type, bool int8) {
  const memory::data_type weight_type = int8 ? memory::data_type::s8 : memory::data_type::bf16;
  const memory::desc src({rows, in}, src_type, memory::format_tag::nc);
  const memory::desc weights({out, in}, weight_type, memory::format_tag::any);
  const memory::desc bias({out}, memory::data_type::f32, memory::format_tag::a);
  const memory::desc dst({rows, out}, memory::data_type::f32, memory::format_tag::nc);
  dnnl::primitive_attr attr;
  if (int8) attr.set_output_scales(1 << 1, {DNNL_RUNTIME_F32_VAL});  // one scale per output
  const dnnl::inner_product_forward::primitive_desc pd(
      {dnnl::prop_kind::forward_inference, src, weights, bias, dst}, attr, onednn_engine());
  Product p;
  p.primitive = dnnl::inner_product_forward(pd);
  for (const auto& m : layouts)
    if (m->get_desc() == pd.weights_desc()) p.weights = m.get();
  if (p.weights) return p;
  layouts.push_back(std::make_unique<memory>(pd.weights_desc(), onednn_engine()));
  memory source({{out, in}, weight_type, memory::format_tag::oi}, onednn_engine(), plain.data_ptr());
  dnnl::stream stream(onednn_engine());
  dnnl::reorder(source, *layouts.back()).execute(stream, source, *layouts.back());
  stream.wait();
  p.weights = layouts.back().get();
  return p;
}

}  // namespace

torch::Tensor PackedLinear::forward(const torch::Tensor& x) const {
  if (x.dim() != 2 || x.size(1) != in_ || !x.is_floating_point())
    throw Error("PackedLinear: expected x [M, " + std::to_string(in_) + "] floating point");
  const int64_t m = x.size(0);
  if (precision_ == LinearPrecision::kInt8 && m > 0 && few_row_int8_applies(m)) return few_row_forward(x);
  torch::Tensor out = torch::empty({m, out_}, x.options().dtype(torch::kFloat));
  if (m == 0) return out;
  dnnl::stream stream(onednn_engine());
  const memory dst({{m, out_}, memory::data_type::f32, memory::format_tag::ab}, onednn_engine(), out.data_ptr());
  if (precision_ == LinearPrecision::kFp32) {
    const torch::Tensor input = x.to(torch::kFloat).contiguous();
    const memory src({{m, in_}, memory::data_type::f32, memory::format_tag::ab}, onednn_engine(), input.data_ptr());
    const memory bias(state_->bias_md, onednn_engine(), state_->bias.data_ptr());
    state_->matmul.execute(stream, {{DNNL_ARG_SRC, src}, {DNNL_ARG_WEIGHTS, state_->fp32_weights},
                                    {DNNL_ARG_BIAS, bias}, {DNNL_ARG_DST, dst}});
    stream.wait();
    return out;
  }
  const bool int8 = precision_ == LinearPrecision::kInt8;
  torch::Tensor input, bias = state_->bias, scales;
  const memory::data_type src_type = int8 ? memory::data_type::u8 : memory::data_type::bf16;
  if (int8) {
    QuantisedActivations q = quantise_activations(x, int8_full_range());
    input = q.values;
    // oneDNN 2.x applies the output scales to the accumulator plus bias: pass bias / scale,
    // less the zero point's share zero x sum_k w_nk.
    scales = (state_->weight_scale * q.scale).contiguous();
    bias = (state_->bias.view({out_}) / scales - state_->weight_sum * static_cast<float>(q.zero)).contiguous();
  } else {
    input = x.to(torch::kBFloat16).contiguous();
  }
  const State::Product* product = nullptr;
  {
    std::lock_guard<std::mutex> lock(state_->mutex);
    auto it = state_->products.find(m);
    if (it == state_->products.end())
      it = state_->products.emplace(m, make_product<State::Product>(state_->plain, state_->layouts, m, in_, out_, src_type, int8)).first;
    product = &it->second;
  }
  const memory src({{m, in_}, src_type, memory::format_tag::nc}, onednn_engine(), input.data_ptr());
  const memory bias_m({{out_}, memory::data_type::f32, memory::format_tag::a}, onednn_engine(), bias.data_ptr());
  std::unordered_map<int, memory> args{
      {DNNL_ARG_SRC, src}, {DNNL_ARG_WEIGHTS, *product->weights}, {DNNL_ARG_BIAS, bias_m}, {DNNL_ARG_DST, dst}};
  if (int8) args[DNNL_ARG_ATTR_OUTPUT_SCALES] = memory({{out_}, memory::data_type::f32, memory::format_tag::a}, onednn_engine(),
                                                      scales.data_ptr());
  product->primitive.execute(stream, args);
  stream.wait();
  return out;
}

torch::Tensor PackedLinear::few_row_forward(const torch::Tensor& x) const {
  {
    std::lock_guard<std::mutex> lock(state_->mutex);
    if (!state_->few_rows) state_->few_rows = std::make_unique<FewRowWeights>(pack_few_row_weights(state_->plain));
  }
  const QuantisedActivations q = quantise_activations(x, /*full_range=*/true);  // VNNI: all 8 bits
  const torch::Tensor acc = few_row_product(q.values, *state_->few_rows).to(torch::kFloat);  // [M, N]
  // x w^T ~ (u - zero) s_x (w_q s_w)^T = (acc - zero sum_k w_q) s_x s_w
  return (acc - state_->weight_sum * static_cast<float>(q.zero)) * (state_->weight_scale * q.scale) + state_->bias;
}

torch::Tensor PackedLinearCache::linear(const torch::Tensor& x, const torch::Tensor& weight, const torch::Tensor& bias,
                                        LinearPrecision precision) {
  if (precision == LinearPrecision::kFp32) {
    const bool packed = gemm_backend() == GemmBackend::kOneDnn && !torch::GradMode::is_enabled() && x.dim() == 2 &&
                        x.scalar_type() == at::kFloat && weight.scalar_type() == at::kFloat && bias.defined() &&
                        x.device().is_cpu();
    if (!packed) return torch::nn::functional::linear(x, weight, bias);
  } else if (torch::GradMode::is_enabled()) {
    throw Error(std::string("PackedLinearCache: ") + linear_precision_name(precision) + " products are inference only");
  }
  TensorStamp stamp = tensor_stamp({&weight, &bias});
  if (!packed_ || stamp != stamp_ || packed_->precision() != precision) {
    packed_ = std::make_shared<PackedLinear>(weight, bias, precision);
    stamp_ = std::move(stamp);
    ++packs_;
  }
  return packed_->forward(x);
}

torch::Tensor PackedLinearCache::memory_bound_linear(const torch::Tensor& x, const torch::Tensor& weight,
                                                     const torch::Tensor& bias, LinearPrecision precision) {
  const int64_t m = x.size(0);
  if (precision != LinearPrecision::kInt8 || m <= kFewRows || !few_row_int8_applies(1)) return linear(x, weight, bias, precision);
  std::vector<torch::Tensor> chunks;
  for (int64_t r = 0; r < m; r += kFewRows) chunks.push_back(linear(x.narrow(0, r, std::min(kFewRows, m - r)), weight, bias, precision));
  return torch::cat(chunks);
}

}  // namespace toi::model
