// The inference-only fast paths against the operations they replace: attention_heads' batched
// oneDNN products (guidance.h), the LSTM's fused steps and side-by-side streams (lstm.h,
// object_features.h), and the folded spatial path's int8 / bf16 products (folded_spatial.h).
#include <gtest/gtest.h>
#include <torch/torch.h>

#include "model/folded_spatial.h"
#include "model/guidance.h"
#include "model/importance_net.h"
#include "model/lstm.h"
#include "model/machine.h"
#include "model/model_test_util.h"
#include "model/onednn_gemm.h"

namespace toi::model {
namespace {

double max_diff(const torch::Tensor& a, const torch::Tensor& b) {
  EXPECT_EQ(a.sizes(), b.sizes());
  return (a.to(torch::kFloat) - b.to(torch::kFloat)).abs().max().item<double>();
}

// The ops path: attention_heads under grad mode (no fast path), with the keys gathered.
torch::Tensor reference_heads(torch::nn::MultiheadAttention a, const torch::Tensor& q, const torch::Tensor& k,
                              const torch::Tensor& v, const torch::Tensor& index = {}) {
  torch::AutoGradMode grad(true);
  return attention_heads(a, q, k, v, index).detach();
}

// fp32: equal to the operations. bf16 products (a CPU with native bf16): near the fp32 path, not
// equal to it; P's softmax and the sums stay fp32, so each output is a convex mix of
// bf16-rounded values.
TEST(FusedAttention, EqualsTheOperationsForOwnAndSharedKeysAndBf16StaysClose) {
  set_gemm_backend(GemmBackend::kOneDnn);
  torch::manual_seed(21);
  torch::nn::MultiheadAttention a(torch::nn::MultiheadAttentionOptions(32, 4));
  a->eval();
  torch::NoGradGuard no_grad;
  // Spatial: q, k, v are chunks of one projection [L, V, 3E] (strided views, read in place).
  const auto qkv = torch::randn({9, 5, 96}).chunk(3, -1);
  const torch::Tensor fp32 = attention_heads(a, qkv[0], qkv[1], qkv[2]);
  EXPECT_LT(max_diff(fp32, reference_heads(a, qkv[0], qkv[1], qkv[2])), 1e-5);
  // DISG: the keys of each object's clip, several clips (one call per object) and one clip
  // (one strided matrix for all objects).
  const torch::Tensor q = torch::randn({9, 5, 32});
  const auto kv = torch::randn({7, 3, 64}).chunk(2, -1);
  const std::vector<torch::Tensor> indices{torch::tensor({0, 0, 1, 2, 2}, torch::kLong), torch::zeros({5}, torch::kLong)};
  for (const torch::Tensor& index : indices) {
    const torch::Tensor got = attention_heads(a, q, kv[0], kv[1], index);
    EXPECT_LT(max_diff(got, reference_heads(a, q, kv[0], kv[1], index)), 1e-5);
  }
  if (!cpu_has_native_bf16()) return;
  const torch::Tensor bf16 = attention_heads(a, qkv[0], qkv[1], qkv[2], {}, /*bf16=*/true);
  EXPECT_EQ(bf16.scalar_type(), torch::kFloat);
  EXPECT_LT(max_diff(bf16, fp32), 0.05);
  EXPECT_GT(max_diff(bf16, fp32), 0.0) << "the bf16 products ran";
  for (const torch::Tensor& index : indices)
    EXPECT_LT(max_diff(attention_heads(a, q, kv[0], kv[1], index, true), attention_heads(a, q, kv[0], kv[1], index)), 0.05);
}

// Hidden 32 takes the AVX-512 cell (one pass, its own exp) where the CPU has it, 12 LibTorch's ops.
TEST(FusedLstm, EqualsTheOperationsAndRunsBothStreamsAlike) {
  set_gemm_backend(GemmBackend::kOneDnn);
  torch::manual_seed(22);
  for (int64_t hidden : {32, 12}) {
    Lstm wide(40, hidden, 2);
    const torch::Tensor gates = torch::randn({6, 5, 4 * hidden}) * 4;  // saturating gates too
    torch::Tensor reference;
    {
      torch::AutoGradMode grad(true);
      reference = wide->forward_projected(gates).detach();
    }
    torch::NoGradGuard no_grad;
    EXPECT_LT(max_diff(wide->forward_projected(gates), reference), 1e-5) << "hidden " << hidden;
  }
  Lstm lstm(40, 12, 2);
  const torch::Tensor projection = torch::randn({6, 5, 48});
  torch::Tensor ops;
  {
    torch::AutoGradMode grad(true);  // the LibTorch-ops path
    ops = lstm->forward_projected(projection).detach();
  }
  torch::NoGradGuard no_grad;
  EXPECT_LT(max_diff(lstm->forward_projected(projection), ops), 1e-5);
  if (!cpu_has_native_bf16()) return;
  // bf16 recurrent products (the reduced-precision heads): near, not equal; fp32 again after.
  lstm->set_recurrent_precision(LinearPrecision::kBf16);
  const torch::Tensor bf16 = lstm->forward_projected(projection);
  EXPECT_LT(max_diff(bf16, ops), 0.02);
  EXPECT_GT(max_diff(bf16, ops), 0.0) << "the bf16 products ran";
  lstm->set_recurrent_precision(LinearPrecision::kFp32);
  EXPECT_LT(max_diff(lstm->forward_projected(projection), ops), 1e-5);
}

// Per-object scores with int8 (and, on CPUs with bf16 kernels, bf16) products in the folded
// spatial path stay near fp32; fp32 is untouched; the scope restores what was set; the reasons'
// passes (heads_without) run on the same products.
TEST(FoldedSpatialPath, Int8AndBf16ProductsStayCloseToFp32) {
  ModelConfig config = test::tiny_config();
  torch::manual_seed(23);
  ImportanceNet net(config);
  net->eval();
  torch::NoGradGuard no_grad;
  const ClipBatch batch = test::random_batch(config, 2, 4, test::tiny_clip_length(), {3, 2});
  const HeadInputs in = net->prepare(batch);
  ASSERT_TRUE(net->folds_spatial());
  const torch::Tensor fp32 = net->heads(in).scores;
  const auto fp32_without = net->heads_without(in, net->guidance_factors());
  std::vector<LinearPrecision> reduced{LinearPrecision::kInt8};
  if (cpu_has_bf16_kernels()) reduced.push_back(LinearPrecision::kBf16);
  for (LinearPrecision p : reduced) {
    {
      HeadsPrecisionScope scope(*net, p);
      EXPECT_EQ(net->heads_precision(), p);
      const LinearPrecision recurrence = cpu_has_native_bf16() ? LinearPrecision::kBf16 : LinearPrecision::kFp32;
      for (const std::string lstm : {"frame_lstm", "flow_lstm"})
        EXPECT_EQ(net->named_modules()["ofe." + lstm]->as<LstmImpl>()->recurrent_precision(), recurrence) << lstm;
      const torch::Tensor got = net->heads(in).scores;
      EXPECT_LT(max_diff(got, fp32), 0.05) << linear_precision_name(p);
      EXPECT_GT(max_diff(got, fp32), 0.0) << linear_precision_name(p) << ": the reduced products ran";
      EXPECT_EQ(got[1][3].item<float>(), 0.f) << "padding stays masked";
      const auto without = net->heads_without(in, net->guidance_factors());
      ASSERT_EQ(without.size(), fp32_without.size());
      for (size_t k = 0; k < without.size(); ++k) EXPECT_LT(max_diff(without[k].scores, fp32_without[k].scores), 0.05);
    }
    EXPECT_EQ(net->heads_precision(), LinearPrecision::kFp32);
    EXPECT_EQ(net->named_modules()["ofe.frame_lstm"]->as<LstmImpl>()->recurrent_precision(), LinearPrecision::kFp32);
    EXPECT_TRUE(torch::equal(net->heads(in).scores, fp32));
  }
}

// DISG's 1x1 scene projection in the folded path: LibTorch's convolution in fp32 (the same
// tokens), a product in the heads' precision otherwise, with the intention mask applied after it
// as before (and not while intention is off).
TEST(FoldedSpatialPath, SceneProjectionRunsInTheHeadsPrecision) {
  ModelConfig config = test::tiny_config();
  torch::manual_seed(29);
  DriverIntentionSemanticsGuidance disg(config, 16);
  disg->eval();
  torch::NoGradGuard no_grad;
  const torch::Tensor maps = torch::rand({2, 16, 3, 5}), yaw = torch::tensor({4.0f, -4.0f});
  const torch::Tensor fp32 = disg->scene_tokens(maps, yaw);  // [15, 2, 32]
  FoldedSpatialPath path;
  EXPECT_TRUE(torch::equal(path.scene_tokens(*disg, maps, yaw), fp32));
  path.set_precision(LinearPrecision::kInt8);
  const torch::Tensor int8 = path.scene_tokens(*disg, maps, yaw);
  EXPECT_GT(max_diff(int8, fp32), 0.0) << "the int8 product ran";
  EXPECT_LT(max_diff(int8, fp32), 0.02 * fp32.abs().max().item<double>());
  disg->set_intention_off(true);
  const torch::Tensor unmasked = disg->scene_tokens(maps, yaw);
  EXPECT_FALSE(torch::allclose(unmasked, fp32)) << "the mask changes the tokens";
  EXPECT_LT(max_diff(path.scene_tokens(*disg, maps, yaw), unmasked), 0.02 * unmasked.abs().max().item<double>());
}

}  // namespace
}  // namespace toi::model
