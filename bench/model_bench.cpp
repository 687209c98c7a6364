// Forward time of the importance network on one full-size clip (configs/paper.yaml: T = 16,
// 320 x 320, N = 5 and 10), its FLOPs and achieved GFLOP/s, beside this machine's measured peak
// (a large SGEMM, through the system BLAS and through oneDNN, and a large channels-last 3x3
// convolution, 2 threads).
//
//   build-x/bench/model_bench --benchmark_repetitions=3 --benchmark_out=model.json --benchmark_out_format=json
//   (--benchmark_filter=Peak|Tiny for the quick ones; the paper-size clip takes ~1-2 s an iteration)
#include <ATen/Parallel.h>
#include <benchmark/benchmark.h>
#include <torch/torch.h>

#include <chrono>
#include <cstdio>
#include <fstream>
#include <memory>

#include "bench_context.h"
#include "config/experiment.h"
#include "model/importance_net.h"
#include "model/machine.h"
#include "model/model_info.h"
#include "model/onednn_gemm.h"

namespace {

using toi::model::ClipBatch;
using toi::model::ImportanceNet;
using toi::model::ModelConfig;

constexpr int64_t kGemm = 2048;
constexpr int64_t kConvBatch = 4, kConvChannels = 128, kConvSize = 80;

double sgemm_flops() { return 2.0 * kGemm * kGemm * kGemm; }
double conv_flops() { return 2.0 * kConvBatch * kConvChannels * kConvChannels * 9 * kConvSize * kConvSize; }

struct ConvInputs {
  torch::Tensor x, w;
};
ConvInputs conv_inputs() {
  return {torch::randn({kConvBatch, kConvChannels, kConvSize, kConvSize}).contiguous(at::MemoryFormat::ChannelsLast),
          torch::randn({kConvChannels, kConvChannels, 3, 3}).contiguous(at::MemoryFormat::ChannelsLast)};
}

using toi::model::GemmBackend;

// The machine's fp32 limit, measured once in this process (model/machine.h).
double peak_gflops() {
  static const double peak = toi::model::measure_machine_rate(false).peak();
  return peak;
}

// arg: 0 the system BLAS (OpenBLAS), 1 oneDNN (model.gemm = onednn).
void BM_PeakSgemm(benchmark::State& state) {
  torch::NoGradGuard no_grad;
  const GemmBackend before = toi::model::gemm_backend();
  toi::model::set_gemm_backend(state.range(0) == 1 ? GemmBackend::kOneDnn : GemmBackend::kBlas);
  torch::Tensor a = torch::randn({kGemm, kGemm}), b = torch::randn({kGemm, kGemm});
  for (auto _ : state) benchmark::DoNotOptimize(torch::mm(a, b));
  toi::model::set_gemm_backend(before);
  state.counters["GFLOPs"] = benchmark::Counter(sgemm_flops() / 1e9, benchmark::Counter::kIsIterationInvariantRate);
}
BENCHMARK(BM_PeakSgemm)->ArgName("onednn")->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_PeakConv3x3ChannelsLast(benchmark::State& state) {
  torch::NoGradGuard no_grad;
  ConvInputs c = conv_inputs();
  for (auto _ : state) benchmark::DoNotOptimize(torch::conv2d(c.x, c.w, {}, 1, 1));
  state.counters["GFLOPs"] = benchmark::Counter(conv_flops() / 1e9, benchmark::Counter::kIsIterationInvariantRate);
}
BENCHMARK(BM_PeakConv3x3ChannelsLast)->Unit(benchmark::kMillisecond)->UseRealTime();

ClipBatch random_clip(const ModelConfig& c, int64_t t, int64_t n) {
  const int64_t s = c.input_size;
  ClipBatch batch;
  batch.frames = torch::rand({1, t, 3, s, s});
  batch.flows = torch::rand({1, t, 3, s, s});
  batch.semantic = torch::rand({1, 3, s, s});
  torch::Tensor lo = torch::rand({1, n, 1, 2}).expand({1, n, t, 2}) * (0.7 * s);
  torch::Tensor hi = lo + torch::rand({1, n, 1, 2}).expand({1, n, t, 2}) * (0.25 * s) + 8.0;
  batch.boxes = torch::cat({lo, hi}, 3).contiguous();
  batch.valid = torch::ones({1, n}, torch::kBool);
  batch.lanes = torch::rand({1, c.lanes, c.lane_points, 2});
  batch.lane_valid = torch::ones({1, c.lanes}, torch::kBool);
  batch.yaw_rate = torch::tensor({1.0f});
  return batch;
}

// args: objects N, precision (0 fp32, 1 bf16), gemm (0 onednn, 1 blas); `file` is a config under
// configs/.
void forward_clip(benchmark::State& state, const char* file) {
  toi::ExperimentConfig config = toi::load_config(std::string(TOI_SOURCE_DIR) + "/configs/" + file);
  if (state.range(1) == 1) config.model.precision = "bf16";
  if (state.range(2) == 1) config.model.gemm = "blas";
  const int64_t t = config.data.clip_length, n = state.range(0);
  static std::map<std::string, ImportanceNet> nets;  // built once per config and precision
  const std::string key = std::string(file) + config.model.precision;
  if (!nets.count(key)) nets.emplace(key, ImportanceNet(config.model));
  ImportanceNet net = nets.at(key);
  toi::model::set_gemm_backend(toi::model::parse_gemm_backend(config.model.gemm));
  net->eval();
  torch::NoGradGuard no_grad;
  ClipBatch batch = random_clip(config.model, t, n);
  const double flops = toi::model::describe_model(config.model, t, n).flops_per_clip;
  // Warm-up: the first forward packs W_ih_l0 for oneDNN, folds BatchNorm and creates the oneDNN
  // primitives; the measured iterations are the steady state of an inference process.
  net->forward(batch);
  for (auto _ : state) benchmark::DoNotOptimize(net->forward(batch).scores);
  state.counters["GFLOP_per_clip"] = flops / 1e9;
  state.counters["GFLOPs"] = benchmark::Counter(flops / 1e9, benchmark::Counter::kIsIterationInvariantRate);
  state.counters["peak_GFLOPs"] = peak_gflops();
}

void BM_ForwardPaperClip(benchmark::State& state) { forward_clip(state, "paper.yaml"); }
BENCHMARK(BM_ForwardPaperClip)->ArgNames({"objects", "bf16", "blas"})
    ->Args({5, 0, 0})->Args({10, 0, 0})->Args({5, 0, 1})->Args({10, 1, 0})
    ->Unit(benchmark::kMillisecond)->UseRealTime()->Iterations(2);

void BM_ForwardTinyClip(benchmark::State& state) { forward_clip(state, "tiny.yaml"); }
BENCHMARK(BM_ForwardTinyClip)->ArgNames({"objects", "bf16", "blas"})->Args({5, 0, 0})->Unit(benchmark::kMillisecond)->UseRealTime();

// Table 2 (docs/baselines.md "Table 2"): the forward time per clip of each network row at paper
// size (configs/ablation/table2_row<K>.yaml over configs/paper.yaml: T = 16, 320 x 320), random
// weights and inputs, fp32, after one warm-up; the paper's "Speed (ms/clip)" column. Args: row K
// (1-5 the baselines, 8 the paper's model), objects N. The saliency rows 6-7 are timed by
// prep_bench (BM_SaliencyFrame).
void BM_ForwardTable2Row(benchmark::State& state) {
  const std::string file = "ablation/table2_row" + std::to_string(state.range(0)) + ".yaml";
  toi::ExperimentConfig config = toi::load_config(std::string(TOI_SOURCE_DIR) + "/configs/" + file);
  const ModelConfig& c = config.model;
  const int64_t t = config.data.clip_length, n = state.range(1);
  ImportanceNet net(c);
  net->eval();
  torch::NoGradGuard no_grad;
  ClipBatch batch = random_clip(c, t, n);
  batch.speed = torch::tensor({8.0f});
  batch.future_yaw_rate = torch::ones({1, c.future_frames});
  batch.future_speed = torch::full({1, c.future_frames}, 8.0f);
  if (c.box_features > 0) batch.box_features = torch::rand({1, n, c.box_features});
  const auto info = toi::model::describe_model(c, t, n);
  net->forward(batch);  // warm-up (packing, folding, primitives)
  for (auto _ : state) benchmark::DoNotOptimize(net->forward(batch).scores);
  state.SetLabel(c.kind);
  state.counters["GFLOP_per_clip"] = info.flops_per_clip / 1e9;
  state.counters["params_M"] = static_cast<double>(info.params_total) / 1e6;
}
BENCHMARK(BM_ForwardTable2Row)->ArgNames({"row", "objects"})
    ->Args({1, 5})->Args({2, 5})->Args({3, 5})->Args({4, 5})->Args({5, 5})->Args({8, 5})
    ->Unit(benchmark::kMillisecond)->UseRealTime()->Iterations(3);

}  // namespace

int main(int argc, char** argv) {
  at::set_num_threads(2);
  return toi::bench::run_benchmarks(argc, argv, {{"torch_threads", std::to_string(at::get_num_threads())}});
}
