#include "model/onednn_gemm.h"

#include <ATen/ExpandUtils.h>
#include <ATen/Parallel.h>
#include <ATen/ops/addmm_cpu_dispatch.h>
#include <ATen/ops/bmm_cpu_dispatch.h>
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

// out [B, M, N] = a [B, M, K] b [B, K, N]: one single-threaded sgemm per batch entry, the batch
// split over the threads (oneDNN runs sequentially inside a parallel region). The attention
// heads' products (80 of 100 x 128 x 100 at paper size) took 6 ms each through the system BLAS.
torch::Tensor bmm_kernel(const torch::Tensor& a, const torch::Tensor& b) {
  if (a.dim() != 3 || b.dim() != 3 || a.size(0) != b.size(0) || a.size(0) == 0 || !eligible(a[0], b[0]))
    return at::cpu::bmm(a, b);
  const int64_t batch = a.size(0), m = a.size(1), n = b.size(2);
  torch::Tensor out = at::empty({batch, m, n}, a.options());
  const torch::Tensor a0 = a[0], b0 = b[0];  // every entry has the layout of the first
  const torch::Tensor ta = operand(a0).tensor.is_same(a0) ? a : a.contiguous();
  const torch::Tensor tb = operand(b0).tensor.is_same(b0) ? b : b.contiguous();
  const Operand pa = operand(ta[0]), pb = operand(tb[0]);
  const float* pa0 = ta.data_ptr<float>();
  const float* pb0 = tb.data_ptr<float>();
  float* po = out.data_ptr<float>();
  std::atomic<int> failed{0};
  at::parallel_for(0, batch, 1, [&](int64_t begin, int64_t end) {
    for (int64_t i = begin; i < end; ++i) {
      const dnnl_status_t status = dnnl_sgemm(pa.trans, pb.trans, m, n, a.size(2), 1.0f, pa0 + i * ta.stride(0), pa.ld,
                                              pb0 + i * tb.stride(0), pb.ld, 0.0f, po + i * m * n, n);
      if (status != dnnl_success) failed.store(static_cast<int>(status));
    }
  });
  if (failed.load() != 0) throw Error("oneDNN sgemm failed with status " + std::to_string(failed.load()));
  calls.fetch_add(1, std::memory_order_relaxed);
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
    library->impl("bmm", TORCH_FN(bmm_kernel));
  });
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

}  // namespace toi::model
