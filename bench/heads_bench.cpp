// The heads' large products at paper size, N = 10 (docs/inference.md "int8 heads"): each
// PackedLinear shape in fp32 / bf16 / int8, the attention heads (batched oneDNN products against
// LibTorch's operations on the system BLAS), and the two LSTM recurrences one after the other
// against side by side; the few-row VNNI kernel alone, its weights in cache and in memory. 2
// threads, as toi runs (the few-row kernel also on 1).
//
//   build/bench/heads_bench --benchmark_repetitions=3 --benchmark_out=heads.json --benchmark_out_format=json
#include <ATen/Parallel.h>
#include <benchmark/benchmark.h>
#include <torch/torch.h>

#include <array>
#include <string>

#include "bench_context.h"
#include "core/process.h"
#include "model/few_row_int8.h"
#include "model/guidance.h"
#include "model/lstm.h"
#include "model/machine.h"
#include "model/onednn_gemm.h"
#include "model/packed_linear.h"

namespace {

using toi::model::LinearPrecision;

// rows x inputs -> outputs of the heads' products (paper size, N = 10).
constexpr std::array<std::array<int64_t, 3>, 5> kShapes{{
    {1000, 1024, 3072},   // 0: spatial MHSA Q/K/V
    {1000, 1024, 1024},   // 1: DISG's folded query
    {100, 1024, 2048},    // 2: DISG's scene keys / values
    {10, 102400, 256},    // 3: an OIE product over the folded heads
    {10, 51200, 1024},    // 4: the LSTM input projection of a new frame (one stream)
}};

// args: shape index, precision (0 fp32, 1 bf16, 2 int8), signed input (0: >= 0, as the ROI means).
void BM_PackedLinear(benchmark::State& state) {
  const auto& [m, k, n] = kShapes[static_cast<size_t>(state.range(0))];
  const auto precision = static_cast<LinearPrecision>(state.range(1));
  if (precision == LinearPrecision::kBf16 && !toi::model::cpu_has_bf16_kernels()) {
    state.SkipWithError("no bf16 kernels on this CPU");
    return;
  }
  torch::NoGradGuard no_grad;
  toi::model::set_gemm_backend(toi::model::GemmBackend::kOneDnn);
  const torch::Tensor w = torch::randn({n, k}) * 0.02, b = torch::randn({n});
  const torch::Tensor x = state.range(2) ? torch::randn({m, k}) : torch::rand({m, k});
  toi::model::PackedLinear packed(w, b, precision);
  for (auto _ : state) benchmark::DoNotOptimize(packed.forward(x));
  state.counters["GFLOPs"] = benchmark::Counter(2.0 * m * k * n / 1e9, benchmark::Counter::kIsIterationInvariantRate);
  state.counters["weight_GBps"] = benchmark::Counter(
      static_cast<double>(n * k) * (precision == LinearPrecision::kFp32 ? 4 : precision == LinearPrecision::kBf16 ? 2 : 1) / 1e9,
      benchmark::Counter::kIsIterationInvariantRate);
}
BENCHMARK(BM_PackedLinear)
    ->ArgNames({"shape", "precision", "signed"})
    ->ArgsProduct({{0, 1, 2, 3, 4}, {0, 1, 2}, {0}})
    ->Args({1, 2, 1})
    ->MinWarmUpTime(0.2)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

// The spatial MHSA's heads, q / k / v chunks of one [100, 10, 3 x 1024] projection. arg: 1 the
// fused path (oneDNN backend, batched products), 0 LibTorch's operations on the system BLAS.
void BM_AttentionHeads(benchmark::State& state) {
  torch::NoGradGuard no_grad;
  toi::model::set_gemm_backend(state.range(0) ? toi::model::GemmBackend::kOneDnn : toi::model::GemmBackend::kBlas);
  torch::nn::MultiheadAttention attention(torch::nn::MultiheadAttentionOptions(1024, 8));
  attention->eval();
  const auto qkv = torch::randn({100, 10, 3072}).chunk(3, -1);
  for (auto _ : state) benchmark::DoNotOptimize(toi::model::attention_heads(attention, qkv[0], qkv[1], qkv[2]));
  toi::model::set_gemm_backend(toi::model::GemmBackend::kOneDnn);
}
BENCHMARK(BM_AttentionHeads)->ArgName("fused")->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond)->UseRealTime();

// The frame and flow LSTMs' recurrences over T = 16 for N = 10 (paper size: H = 256, 2 layers).
// arg: 1 side by side (one thread each, as ObjectFeatureExtractor runs them), 0 one after the other.
void BM_LstmRecurrences(benchmark::State& state) {
  torch::NoGradGuard no_grad;
  toi::model::set_gemm_backend(toi::model::GemmBackend::kOneDnn);
  std::array<toi::model::Lstm, 2> lstms{toi::model::Lstm(64, 256, 2), toi::model::Lstm(64, 256, 2)};
  const torch::Tensor projection = torch::randn({10, 16, 1024});
  for (auto _ : state) {
    if (state.range(0)) {
      at::parallel_for(0, 2, 1, [&](int64_t begin, int64_t end) {
        torch::NoGradGuard inner;
        for (int64_t s = begin; s < end; ++s) benchmark::DoNotOptimize(lstms[static_cast<size_t>(s)]->forward_projected(projection));
      });
    } else {
      for (auto& l : lstms) benchmark::DoNotOptimize(l->forward_projected(projection));
    }
  }
}
BENCHMARK(BM_LstmRecurrences)->ArgName("side_by_side")->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond)->UseRealTime();

// The few-row VNNI kernel alone (model/few_row_int8.h), 10 rows. args: in memory (0: 64 x 16,384
// weights, 1 MB, which stay in cache between calls; 1: 1,024 x 51,200, the LSTM projection of one
// stream, after a 64 MB pass that evicts them), threads. In cache the kernel runs at its compute
// rate (vpdpbusd_G_per_core: 64 multiply-adds each, against the int8 convolution's rate over the
// threads); in memory, both bounds at once (docs/inference.md "The LSTM projection: both
// bounds at once").
void BM_FewRowProduct(benchmark::State& state) {
  if (!toi::model::few_row_int8_available()) {
    state.SkipWithError("no AVX-512 VNNI on this CPU");
    return;
  }
  const bool memory = state.range(0) != 0;
  const int threads = static_cast<int>(state.range(1));
  const int64_t m = 10, n = memory ? 1024 : 64, k = memory ? 51200 : 16384;
  torch::manual_seed(0);
  const toi::model::FewRowWeights w =
      toi::model::pack_few_row_weights(torch::randint(-127, 128, {n, k}, torch::kLong).to(torch::kChar));
  const torch::Tensor x = torch::randint(0, 256, {m, k}, torch::kLong).to(torch::kByte);
  torch::Tensor evict = memory ? torch::ones({int64_t{64} << 20}, torch::kByte) : torch::Tensor();
  at::set_num_threads(threads);
  for (auto _ : state) {
    if (memory) {
      state.PauseTiming();
      evict.add_(1);
      state.ResumeTiming();
    }
    benchmark::DoNotOptimize(toi::model::few_row_product(x, w));
  }
  at::set_num_threads(2);
  state.counters["weight_GBps"] = benchmark::Counter(static_cast<double>(n * k) / 1e9, benchmark::Counter::kIsIterationInvariantRate);
  state.counters["vpdpbusd_G_per_core"] =
      benchmark::Counter(static_cast<double>(m * n * k) / 64 / 1e9 / threads, benchmark::Counter::kIsIterationInvariantRate);
  if (memory) state.counters["read_GBps"] = toi::model::measure_read_gbps();  // the machine's, this minute
}
BENCHMARK(BM_FewRowProduct)
    ->ArgNames({"memory", "threads"})
    ->ArgsProduct({{0, 1}, {1, 2}})
    ->MinWarmUpTime(0.2)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

}  // namespace

int main(int argc, char** argv) {
  toi::keep_freed_memory();  // as toi's main: MB-sized temporaries reuse their pages
  at::set_num_threads(2);
  return toi::bench::run_benchmarks(argc, argv, {{"torch_threads", std::to_string(at::get_num_threads())}});
}
