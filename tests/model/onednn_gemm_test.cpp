// The oneDNN GEMM backend against LibTorch's own CPU kernels (the system BLAS): every operand
// layout mm / addmm meet in the model and its gradients and the fallbacks (PackedLinear:
// packed_linear_test.cpp). Each test also checks that oneDNN really computed the products (a call counter),
// so a silent fallback to BLAS cannot pass.
#include <gtest/gtest.h>
#include <torch/torch.h>

#include <functional>

#include "core/error.h"
#include "model/importance_net.h"
#include "model/model_test_util.h"
#include "model/onednn_gemm.h"

namespace toi::model {
namespace {

// Sets a backend for one test and restores the previous one.
class BackendScope {
 public:
  explicit BackendScope(GemmBackend b) : previous_(gemm_backend()) { set_gemm_backend(b); }
  ~BackendScope() { set_gemm_backend(previous_); }

 private:
  GemmBackend previous_;
};

template <class F>
torch::Tensor with_backend(GemmBackend b, F f) {
  BackendScope scope(b);
  return f();
}

void expect_close(const torch::Tensor& a, const torch::Tensor& b, double tol = 1e-4) {
  ASSERT_EQ(a.sizes(), b.sizes());
  const double scale = std::max(1.0, b.abs().max().item<double>());
  EXPECT_LE((a - b).abs().max().item<double>(), tol * scale);
}

// f() on oneDNN equals f() on the system BLAS, and oneDNN computed exactly one product.
void expect_onednn_matches_blas(const std::function<torch::Tensor()>& f) {
  const torch::Tensor ref = with_backend(GemmBackend::kBlas, f);
  const int64_t before = onednn_gemm_calls();
  const torch::Tensor got = with_backend(GemmBackend::kOneDnn, f);
  EXPECT_EQ(onednn_gemm_calls(), before + 1);
  expect_close(got, ref);
}

TEST(OnednnGemm, MmMatchesBlasForEveryOperandLayout) {
  torch::manual_seed(1);
  const torch::Tensor a = torch::randn({37, 53}), b = torch::randn({53, 29});
  const std::vector<std::pair<torch::Tensor, torch::Tensor>> cases = {
      {a, b},                                              // N, N
      {a.t().contiguous().t(), b},                         // T, N
      {a, b.t().contiguous().t()},                         // N, T
      {a.t().contiguous().t(), b.t().contiguous().t()},    // T, T
      {torch::randn({37, 106}).slice(1, 0, 106, 2), b},    // strided columns: copied
      {torch::randn({40, 53}).narrow(0, 2, 37), b},        // row view with a leading dimension
      {torch::randn({1, 53}), b},                          // one row
      {a, torch::randn({53, 1})},                          // one column
  };
  for (const auto& [x, y] : cases) expect_onednn_matches_blas([&] { return torch::mm(x, y); });
}

// bmm: the layouts of the attention heads (transposed views, a batch stride that is not the
// entry size, an expanded operand) and one that is copied first.
TEST(OnednnGemm, BmmMatchesBlasForEveryOperandLayout) {
  torch::manual_seed(11);
  const torch::Tensor a = torch::randn({6, 17, 23}), b = torch::randn({6, 23, 13});
  const std::vector<std::pair<torch::Tensor, torch::Tensor>> cases = {
      {a, b},
      {a.transpose(1, 2).contiguous().transpose(1, 2), b},               // T, N
      {a, torch::randn({6, 13, 23}).transpose(1, 2)},                    // N, T (keys^T)
      {torch::randn({17, 6, 23}).transpose(0, 1), b},                    // batch stride 23, row stride 138
      {a, torch::randn({1, 23, 13}).expand({6, 23, 13})},                // batch stride 0
      {torch::randn({6, 17, 46}).slice(2, 0, 46, 2), b},                 // strided columns: copied
  };
  for (const auto& [x, y] : cases) expect_onednn_matches_blas([&] { return torch::bmm(x, y); });
  const torch::Tensor empty = with_backend(GemmBackend::kOneDnn, [&] { return torch::bmm(a.narrow(0, 0, 0), b.narrow(0, 0, 0)); });
  EXPECT_EQ(empty.sizes(), (std::vector<int64_t>{0, 17, 13}));
}

TEST(OnednnGemm, AddmmHonoursBetaAlphaAndBroadcastBias) {
  torch::manual_seed(2);
  const torch::Tensor a = torch::randn({12, 40}), b = torch::randn({40, 9});
  const std::vector<torch::Tensor> selves = {torch::randn({9}), torch::randn({12, 9}), torch::randn({1, 9}),
                                             torch::randn({12, 1})};
  for (const auto& self : selves) {
    for (double beta : {1.0, 0.5, 0.0}) expect_onednn_matches_blas([&] { return torch::addmm(self, a, b, beta, 2.0); });
  }
  // beta = 0 ignores self entirely, NaN included (BLAS semantics).
  const torch::Tensor nan_self = torch::full({12, 9}, std::nan(""));
  const torch::Tensor got = with_backend(GemmBackend::kOneDnn, [&] { return torch::addmm(nan_self, a, b, 0.0); });
  EXPECT_FALSE(got.isnan().any().item<bool>());
  // self is never written to.
  torch::Tensor self = torch::ones({12, 9});
  with_backend(GemmBackend::kOneDnn, [&] { return torch::addmm(self, a, b); });
  EXPECT_TRUE(torch::equal(self, torch::ones({12, 9})));
}

TEST(OnednnGemm, LinearAndItsGradientsMatchBlas) {
  torch::manual_seed(3);
  const torch::Tensor x0 = torch::randn({3, 7, 64}), w0 = torch::randn({32, 64}) * 0.1, b0 = torch::randn({32});
  auto run = [&](GemmBackend backend) {
    BackendScope scope(backend);
    torch::Tensor x = x0.clone().requires_grad_(true), w = w0.clone().requires_grad_(true),
                  b = b0.clone().requires_grad_(true);
    torch::Tensor y = torch::nn::functional::linear(x, w, b);
    (y * y).sum().backward();
    return std::vector<torch::Tensor>{y.detach(), x.grad(), w.grad(), b.grad()};
  };
  const auto ref = run(GemmBackend::kBlas);
  const int64_t before = onednn_gemm_calls();
  const auto got = run(GemmBackend::kOneDnn);
  EXPECT_GE(onednn_gemm_calls(), before + 3);  // forward, d/dx and d/dw
  for (size_t i = 0; i < ref.size(); ++i) expect_close(got[i], ref[i]);
}

TEST(OnednnGemm, OtherDtypesAndEmptySizesFallBack) {
  BackendScope scope(GemmBackend::kOneDnn);
  const int64_t before = onednn_gemm_calls();
  const torch::Tensor d = torch::randn({5, 4}, torch::kDouble);
  EXPECT_TRUE(torch::allclose(torch::mm(d, d.t()), torch::matmul(d, d.t())));
  EXPECT_EQ(torch::mm(torch::randn({0, 4}), torch::randn({4, 3})).sizes(), (std::vector<int64_t>{0, 3}));
  EXPECT_TRUE(torch::equal(torch::mm(torch::randn({2, 0}), torch::randn({0, 3})), torch::zeros({2, 3})));
  EXPECT_EQ(onednn_gemm_calls(), before);
  EXPECT_THROW(torch::mm(torch::randn({2, 3}), torch::randn({4, 5})), c10::Error);  // LibTorch's own message
}

TEST(OnednnGemm, ParseNamesTheChoices) {
  EXPECT_EQ(parse_gemm_backend("onednn"), GemmBackend::kOneDnn);
  EXPECT_EQ(parse_gemm_backend("blas"), GemmBackend::kBlas);
  try {
    parse_gemm_backend("mkl");
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("onednn | blas"), std::string::npos) << e.what();
  }
}

TEST(OnednnGemm, TinyModelScoresAndGradientsMatchBlas) {
  torch::manual_seed(6);
  ModelConfig config = test::tiny_config();
  ClipBatch batch = test::random_batch(config, 2, 3, test::tiny_clip_length(), {3, 2});
  auto run = [&](const std::string& gemm, bool train) {
    config.gemm = gemm;
    torch::manual_seed(7);
    ImportanceNet net(config);
    if (!train) {
      net->eval();
      torch::NoGradGuard no_grad;
      return std::vector<torch::Tensor>{net->forward(batch).scores};
    }
    net->train();
    torch::Tensor s = net->forward(batch).scores;
    s.sum().backward();
    std::vector<torch::Tensor> out{s.detach()};
    for (const auto& p : net->parameters())
      if (p.grad().defined()) out.push_back(p.grad());
    return out;
  };
  for (bool train : {false, true}) {
    const auto ref = run("blas", train);
    const int64_t before = onednn_gemm_calls();
    const auto got = run("onednn", train);
    EXPECT_GT(onednn_gemm_calls(), before);
    ASSERT_EQ(got.size(), ref.size());
    for (size_t i = 0; i < ref.size(); ++i) expect_close(got[i], ref[i], 1e-3);
  }
  set_gemm_backend(GemmBackend::kOneDnn);  // the default of every config
}

}  // namespace
}  // namespace toi::model
