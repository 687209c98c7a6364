#include "model/onednn_gemm.h"

#include <ATen/ExpandUtils.h>
#include <ATen/ops/addmm_cpu_dispatch.h>
#include <ATen/ops/mm_cpu_dispatch.h>
#include <oneapi/dnnl/dnnl.hpp>
#include <torch/library.h>

#include <array>
#include <atomic>
#include <mutex>

#include "core/error.h"

namespace toi::model {
namespace {

std::atomic<bool> use_onednn{false};
std::atomic<int64_t> calls{0};

// One operand of dnnl_sgemm (row-major): 'N' with leading dimension stride(0) when rows are
// contiguous, 'T' with stride(1) when columns are; anything else is copied to contiguous.
struct Operand {
  torch::Tensor tensor;
  char trans = 'N';
  int64_t ld = 0;
};

Operand operand(const torch::Tensor& x) {
  const int64_t rows = x.size(0), cols = x.size(1);
  if (x.stride(1) == 1 && x.stride(0) >= std::max<int64_t>(cols, 1)) return {x, 'N', x.stride(0)};
  if (x.stride(0) == 1 && x.stride(1) >= std::max<int64_t>(rows, 1)) return {x, 'T', x.stride(1)};
  torch::Tensor c = x.contiguous();
  return {c, 'N', cols};
}

bool eligible(const torch::Tensor& a, const torch::Tensor& b) {
  return use_onednn.load(std::memory_order_relaxed) && a.dim() == 2 && b.dim() == 2 &&
         a.scalar_type() == at::kFloat && b.scalar_type() == at::kFloat && a.layout() == at::kStrided &&
         b.layout() == at::kStrided && a.size(1) == b.size(0) && a.size(0) > 0 && a.size(1) > 0 &&
         b.size(1) > 0 && !a.is_conj() && !b.is_conj() && !a.is_neg() && !b.is_neg();
}

// out [M, N] (contiguous, fp32) = alpha * a [M, K] b [K, N] + beta * out.
void sgemm(const torch::Tensor& a, const torch::Tensor& b, float alpha, float beta, torch::Tensor& out) {
  const Operand oa = operand(a), ob = operand(b);
  const int64_t m = a.size(0), k = a.size(1), n = b.size(1);
  const dnnl_status_t status = dnnl_sgemm(oa.trans, ob.trans, m, n, k, alpha, oa.tensor.data_ptr<float>(), oa.ld,
                                          ob.tensor.data_ptr<float>(), ob.ld, beta, out.data_ptr<float>(), n);
  if (status != dnnl_success) throw Error("oneDNN sgemm failed with status " + std::to_string(status));
  calls.fetch_add(1, std::memory_order_relaxed);
}

torch::Tensor mm_kernel(const torch::Tensor& a, const torch::Tensor& b) {
  if (!eligible(a, b)) return at::cpu::mm(a, b);
  torch::Tensor out = at::empty({a.size(0), b.size(1)}, a.options());
  sgemm(a, b, 1.0f, 0.0f, out);
  return out;
}

torch::Tensor addmm_kernel(const torch::Tensor& self, const torch::Tensor& a, const torch::Tensor& b,
                           const at::Scalar& beta, const at::Scalar& alpha) {
  const int64_t m = a.dim() == 2 ? a.size(0) : 0, n = b.dim() == 2 ? b.size(1) : 0;
  const std::array<int64_t, 2> shape{m, n};
  if (!eligible(a, b) || self.scalar_type() != at::kFloat || self.dim() > 2 ||
      !at::is_expandable_to(self.sizes(), shape))
    return at::cpu::addmm(self, a, b, beta, alpha);
  const float beta_f = beta.toFloat();
  torch::Tensor out = at::empty({m, n}, a.options());
  if (beta_f != 0.0f) out.copy_(self.expand({m, n}));  // beta 0: self is ignored, NaN included
  sgemm(a, b, alpha.toFloat(), beta_f, out);
  return out;
}

// Drops the dispatcher's "Overriding a previously registered kernel" notice, which is the point.
class QuietHandler : public c10::WarningHandler {
 public:
  void process(const c10::SourceLocation&, const std::string&, const bool) override {}
};

void register_kernels() {
  static std::once_flag once;
  std::call_once(once, [] {
    QuietHandler quiet;
    c10::Warning::WarningHandlerGuard guard(&quiet);
    static torch::Library* library =
        new torch::Library(torch::Library::IMPL, "aten", c10::DispatchKey::CPU, __FILE__, __LINE__);
    library->impl("mm", TORCH_FN(mm_kernel));
    library->impl("addmm", TORCH_FN(addmm_kernel));
  });
}

dnnl::engine& engine() {
  static dnnl::engine e(dnnl::engine::kind::cpu, 0);
  return e;
}

}  // namespace

void set_gemm_backend(GemmBackend backend) {
  if (backend == GemmBackend::kOneDnn) register_kernels();
  use_onednn.store(backend == GemmBackend::kOneDnn);
}

GemmBackend gemm_backend() { return use_onednn.load() ? GemmBackend::kOneDnn : GemmBackend::kBlas; }

GemmBackend parse_gemm_backend(const std::string& name) {
  if (name == "onednn") return GemmBackend::kOneDnn;
  if (name == "blas") return GemmBackend::kBlas;
  throw Error("model.gemm: '" + name + "' (expected onednn | blas)");
}

int64_t onednn_gemm_calls() { return calls.load(); }

// ---- PackedLinear ----

struct PackedLinear::State {
  dnnl::matmul primitive;
  dnnl::memory weights;                  // [K, N] in the primitive's blocked layout
  dnnl::memory::desc src, dst, bias_md;  // runtime M
  torch::Tensor bias;                    // [1, N] fp32 contiguous
};

PackedLinear::PackedLinear(const torch::Tensor& weight, const torch::Tensor& bias) : state_(std::make_unique<State>()) {
  if (weight.dim() != 2 || !bias.defined() || bias.dim() != 1 || bias.size(0) != weight.size(0))
    throw Error("PackedLinear: expected weight [N, K] and bias [N]");
  using dnnl::memory;
  out_ = weight.size(0);
  in_ = weight.size(1);
  const memory::dim runtime = DNNL_RUNTIME_DIM_VAL;
  state_->src = memory::desc({runtime, in_}, memory::data_type::f32, memory::format_tag::ab);
  state_->dst = memory::desc({runtime, out_}, memory::data_type::f32, memory::format_tag::ab);
  state_->bias_md = memory::desc({1, out_}, memory::data_type::f32, memory::format_tag::ab);
  const memory::desc any_weights({in_, out_}, memory::data_type::f32, memory::format_tag::any);
  const dnnl::matmul::primitive_desc pd(dnnl::matmul::desc(state_->src, any_weights, state_->bias_md, state_->dst),
                                        engine());
  state_->primitive = dnnl::matmul(pd);
  torch::Tensor w = weight.detach().to(torch::kFloat).contiguous();  // [N, K] = [K, N] in "ba"
  memory plain({{in_, out_}, memory::data_type::f32, memory::format_tag::ba}, engine(), w.data_ptr());
  state_->weights = memory(pd.weights_desc(), engine());
  dnnl::stream stream(engine());
  dnnl::reorder(plain, state_->weights).execute(stream, plain, state_->weights);
  stream.wait();
  state_->bias = bias.detach().to(torch::kFloat).contiguous().view({1, out_}).clone();
}

PackedLinear::~PackedLinear() = default;

torch::Tensor PackedLinear::forward(const torch::Tensor& x) const {
  if (x.dim() != 2 || x.size(1) != in_ || x.scalar_type() != at::kFloat)
    throw Error("PackedLinear: expected fp32 x [M, " + std::to_string(in_) + "]");
  torch::Tensor input = x.contiguous();
  const int64_t m = input.size(0);
  torch::Tensor out = torch::empty({m, out_}, input.options());
  if (m == 0) return out;
  using dnnl::memory;
  const memory src(memory::desc({m, in_}, memory::data_type::f32, memory::format_tag::ab), engine(), input.data_ptr());
  const memory dst(memory::desc({m, out_}, memory::data_type::f32, memory::format_tag::ab), engine(), out.data_ptr());
  const memory bias(state_->bias_md, engine(), state_->bias.data_ptr());
  dnnl::stream stream(engine());
  state_->primitive.execute(stream, {{DNNL_ARG_SRC, src}, {DNNL_ARG_WEIGHTS, state_->weights},
                                     {DNNL_ARG_BIAS, bias}, {DNNL_ARG_DST, dst}});
  stream.wait();
  calls.fetch_add(1, std::memory_order_relaxed);
  return out;
}

torch::Tensor PackedLinearCache::linear(const torch::Tensor& x, const torch::Tensor& weight, const torch::Tensor& bias) {
  const bool packed = gemm_backend() == GemmBackend::kOneDnn && !torch::GradMode::is_enabled() && x.dim() == 2 &&
                      x.scalar_type() == at::kFloat && weight.scalar_type() == at::kFloat && bias.defined() &&
                      x.device().is_cpu();
  if (!packed) return torch::nn::functional::linear(x, weight, bias);
  TensorStamp stamp = tensor_stamp({&weight, &bias});
  if (!packed_ || stamp != stamp_) {
    packed_ = std::make_shared<PackedLinear>(weight, bias);
    stamp_ = std::move(stamp);
  }
  return packed_->forward(x);
}

}  // namespace toi::model
