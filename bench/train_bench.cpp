// Training and evaluation throughput of the importance network (clips/s) with the FLOPs of a
// step, beside this machine's measured peak (a large SGEMM, 2 threads):
//   BM_TrainStep/frozen    one SGD step (forward + BCE/focal loss + backward + update) on B clips
//                          whose backbone maps come from the frozen-map cache (steady state:
//                          every frame's map already computed); bf16:1 with the forward under
//                          bf16 autocast (train.autocast=bf16)
//   BM_TrainStep/finetune  the same, end to end through the three ResNet18 backbones
//   BM_FrozenMapsPerFrame  computing one frame's maps once (V and M backbones, no grad): the
//                          one-off cost frozen mode pays per frame of the data set
//   BM_EvalClips           steady-state evaluation of consecutive clips: each new clip brings one
//                          new frame (V and M maps) and one semantic map, then the heads
//   BM_DataParallelStep    one data-parallel SGD step of a global batch of B clips split over
//                          W ranks (this process is rank 0; the others are this program re-run
//                          as helpers), gradients summed through c10d Gloo over loopback:
//                          clips/s, all-reduce ms and bytes a step
//   BM_GradientAllReduce   the all-reduce alone (no compute, so no rank waits for another), of
//                          the gradient volume of a model's trained parameters: tiny finetune
//                          (every parameter), paper size frozen (everything but the backbones)
// Paper size: configs/paper.yaml (320 x 320, T = 16, C = 512), N = 5 objects a clip.
//
//   build-x/bench/train_bench --benchmark_filter='DataParallel|AllReduce' --benchmark_repetitions=5
//       --benchmark_out=train_dp.json --benchmark_out_format=json      (data-parallel, ~2 min)
//   build-x/bench/train_bench --benchmark_filter=Tiny --benchmark_repetitions=3
//       --benchmark_out=train.json --benchmark_out_format=json        (quick)
//   build-x/bench/train_bench --benchmark_filter=Paper --benchmark_out=train_paper.json
//       --benchmark_out_format=json      (paper size: several GB of RAM, minutes)
#include <ATen/Parallel.h>
#include <benchmark/benchmark.h>
#include <torch/torch.h>

#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <cstring>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "bench_context.h"
#include "config/experiment.h"
#include "core/process.h"
#include "model/importance_net.h"
#include "model/machine.h"
#include "model/model_info.h"
#include "train/distributed.h"
#include "train/loss.h"

namespace {

using toi::model::BackboneKind;
using toi::model::ClipBatch;
using toi::model::ImportanceNet;

constexpr int64_t kObjects = 5;
constexpr int64_t kGemm = 2048;

double peak_sgemm_gflops() {
  static const double peak = toi::model::measure_machine_rate(false).sgemm_gflops;
  return peak;
}

toi::ExperimentConfig config_of(const char* file) {
  return toi::load_config(std::string(TOI_SOURCE_DIR) + "/configs/" + file);
}

double flops_of(const toi::model::ModelConfig& c, int64_t t, int64_t n, bool backbones) {
  double f = 0;
  for (const auto& [part, flops] : toi::model::flops_per_clip(c, t, n))
    if (backbones || part != "backbones") f += flops;
  return f;
}

// A batch of b clips with n objects each; images or (frozen) maps, random.
ClipBatch random_batch(const toi::model::ModelConfig& c, int64_t b, int64_t t, int64_t n, bool maps) {
  const int64_t s = c.input_size, ch = 8 * c.backbone_width, cells = s / 32;
  ClipBatch batch;
  if (maps) {
    batch.frame_maps = torch::rand({b, t, ch, cells, cells});
    batch.flow_maps = torch::rand({b, t, ch, cells, cells});
    batch.semantic_maps = torch::rand({b, ch, cells, cells});
  } else {
    batch.frames = torch::rand({b, t, 3, s, s});
    batch.flows = torch::rand({b, t, 3, s, s});
    batch.semantic = torch::rand({b, 3, s, s});
  }
  auto lo = torch::rand({b, n, 1, 2}).expand({b, n, t, 2}) * (0.7 * s);
  auto hi = lo + torch::rand({b, n, 1, 2}).expand({b, n, t, 2}) * (0.25 * s) + 8.0;
  batch.boxes = torch::cat({lo, hi}, 3).contiguous();
  batch.valid = torch::ones({b, n}, torch::kBool);
  batch.lanes = torch::rand({b, c.lanes, c.lane_points, 2});
  batch.lane_valid = torch::ones({b, c.lanes}, torch::kBool);
  batch.yaw_rate = torch::randn({b}) * 3.0;
  return batch;
}

bool is_backbone(const std::string& name) { return name.find("backbone.") != std::string::npos; }

// args: frozen (1) or finetune (0), clips per step B, bf16 autocast of the forward (1) or fp32 (0;
// train.autocast, as the trainer runs it: the loss reads fp32 logits).
void train_step(benchmark::State& state, const char* file) {
  toi::keep_freed_memory();  // as the toi process runs (core/process.h)
  const toi::ExperimentConfig config = config_of(file);
  const bool frozen = state.range(0) == 1;
  const std::string autocast = state.range(2) == 1 ? "bf16" : "fp32";
  if (autocast == "bf16" && !toi::model::cpu_has_bf16_kernels()) {
    state.SkipWithError("bf16 autocast: no AVX-512 on this CPU");
    return;
  }
  const int64_t b = state.range(1), t = config.data.clip_length;
  torch::manual_seed(0);
  ImportanceNet net(config.model);
  net->train();
  std::vector<torch::Tensor> params;
  for (auto& p : net->named_parameters()) {
    if (frozen && is_backbone(p.key())) {
      p.value().set_requires_grad(false);
      continue;
    }
    params.push_back(p.value());
  }
  if (frozen)
    for (auto kind : {BackboneKind::kFrame, BackboneKind::kFlow, BackboneKind::kSemantic})
      if (auto bb = net->backbone(kind); !bb.is_empty()) bb->eval();
  torch::optim::SGD sgd(params, torch::optim::SGDOptions(config.train.lr)
                                    .momentum(config.train.momentum)
                                    .weight_decay(config.train.weight_decay));
  const ClipBatch batch = random_batch(config.model, b, t, kObjects, frozen);
  const auto labels = (torch::rand({b, kObjects}) < 0.3).to(torch::kFloat);
  auto step = [&] {
    torch::Tensor logits;
    {
      toi::model::PrecisionScope scope(autocast);
      logits = net->forward(batch).logits;
    }
    const auto loss = toi::train::importance_loss(logits.to(torch::kFloat), labels, batch.valid,
                                                  config.train.focal_gamma, config.train.focal_alpha);
    sgd.zero_grad();
    loss.total.backward();
    sgd.step();
    return loss.total.item<double>();
  };
  step();  // warm-up (allocations, oneDNN primitive creation)
  for (auto _ : state) benchmark::DoNotOptimize(step());
  // A training step costs about 3 forward passes (forward, and backward w.r.t. activations and
  // weights) of the parts that train; frozen backbones cost nothing per step (cached maps).
  const double fwd = flops_of(config.model, t, kObjects, !frozen) * b;
  state.counters["clips_per_s"] = benchmark::Counter(static_cast<double>(b), benchmark::Counter::kIsIterationInvariantRate);
  state.counters["GFLOP_per_step"] = 3.0 * fwd / 1e9;
  state.counters["GFLOPs"] = benchmark::Counter(3.0 * fwd / 1e9, benchmark::Counter::kIsIterationInvariantRate);
  state.counters["peak_GFLOPs"] = peak_sgemm_gflops();
  state.counters["objects"] = kObjects;
}

void BM_TrainStepPaper(benchmark::State& state) { train_step(state, "paper.yaml"); }
// Finetune at paper size with B = 8 needs tens of GB of activations: measured at B = 1 and 2.
BENCHMARK(BM_TrainStepPaper)->ArgNames({"frozen", "clips", "bf16"})->Args({1, 8, 0})->Args({1, 8, 1})->Args({0, 1, 0})->Args({0, 2, 0})
    ->Unit(benchmark::kMillisecond)->UseRealTime()->Iterations(2);
void BM_TrainStepTiny(benchmark::State& state) { train_step(state, "tiny.yaml"); }
BENCHMARK(BM_TrainStepTiny)->ArgNames({"frozen", "clips", "bf16"})->Args({1, 8, 0})->Args({0, 8, 0})
    ->Unit(benchmark::kMillisecond)->UseRealTime();

// One frame's V and M maps (the per-frame cost the frozen cache pays once).
void frozen_maps(benchmark::State& state, const char* file) {
  const toi::ExperimentConfig config = config_of(file);
  ImportanceNet net(config.model);
  net->eval();
  torch::NoGradGuard no_grad;
  const int64_t s = config.model.input_size;
  const auto image = torch::rand({1, 3, s, s});
  auto once = [&] {
    benchmark::DoNotOptimize(net->backbone_maps(BackboneKind::kFrame, image));
    benchmark::DoNotOptimize(net->backbone_maps(BackboneKind::kFlow, image));
  };
  once();
  for (auto _ : state) once();
  const double flops = 2.0 * 2.0 * toi::model::resnet18_macs(config.model.backbone_width, s);
  state.counters["frames_per_s"] = benchmark::Counter(1.0, benchmark::Counter::kIsIterationInvariantRate);
  state.counters["GFLOPs"] = benchmark::Counter(flops / 1e9, benchmark::Counter::kIsIterationInvariantRate);
  state.counters["peak_GFLOPs"] = peak_sgemm_gflops();
}
void BM_FrozenMapsPerFramePaper(benchmark::State& state) { frozen_maps(state, "paper.yaml"); }
BENCHMARK(BM_FrozenMapsPerFramePaper)->Unit(benchmark::kMillisecond)->UseRealTime()->Iterations(5);
void BM_FrozenMapsPerFrameTiny(benchmark::State& state) { frozen_maps(state, "tiny.yaml"); }
BENCHMARK(BM_FrozenMapsPerFrameTiny)->Unit(benchmark::kMillisecond)->UseRealTime();

// Steady-state evaluation of a batch of consecutive clips: per clip one new frame (V, M maps) and
// one semantic map are computed, the other T - 1 frames' maps come from the cache.
void eval_clips(benchmark::State& state, const char* file) {
  const toi::ExperimentConfig config = config_of(file);
  const int64_t b = state.range(0), t = config.data.clip_length, s = config.model.input_size;
  ImportanceNet net(config.model);
  net->eval();
  torch::NoGradGuard no_grad;
  ClipBatch batch = random_batch(config.model, b, t, kObjects, /*maps=*/true);
  const auto images = torch::rand({b, 3, s, s});
  auto once = [&] {
    auto v = net->backbone_maps(BackboneKind::kFrame, images);
    auto m = net->backbone_maps(BackboneKind::kFlow, images);
    auto g = net->backbone_maps(BackboneKind::kSemantic, images);
    // The new frame is the last of each clip.
    batch.frame_maps.select(1, t - 1).copy_(v);
    batch.flow_maps.select(1, t - 1).copy_(m);
    batch.semantic_maps.copy_(g);
    return net->forward(batch).scores;
  };
  once();
  for (auto _ : state) benchmark::DoNotOptimize(once());
  const double flops = b * (flops_of(config.model, t, kObjects, false) +
                            3.0 * 2.0 * toi::model::resnet18_macs(config.model.backbone_width, s));
  state.counters["clips_per_s"] = benchmark::Counter(static_cast<double>(b), benchmark::Counter::kIsIterationInvariantRate);
  state.counters["GFLOP_per_batch"] = flops / 1e9;
  state.counters["GFLOPs"] = benchmark::Counter(flops / 1e9, benchmark::Counter::kIsIterationInvariantRate);
  state.counters["peak_GFLOPs"] = peak_sgemm_gflops();
}
void BM_EvalClipsPaper(benchmark::State& state) { eval_clips(state, "paper.yaml"); }
BENCHMARK(BM_EvalClipsPaper)->ArgNames({"clips"})->Arg(8)->Unit(benchmark::kMillisecond)->UseRealTime()->Iterations(2);
void BM_EvalClipsTiny(benchmark::State& state) { eval_clips(state, "tiny.yaml"); }
BENCHMARK(BM_EvalClipsTiny)->ArgNames({"clips"})->Arg(8)->Unit(benchmark::kMillisecond)->UseRealTime();

// ---- data parallel: rank 0 here, helpers are this program re-run with --toi-rank=R -----------
constexpr int kDpSteps = 10;  // timed steps a repetition (the helpers run warm-up + these)
constexpr int kDpWarmup = 2;

// What every rank of one measurement runs (passed to helpers on their command line).
struct RankJob {
  std::string kind;    // step (forward, backward, all-reduce, SGD) | allreduce (gradients only,
                       // every parameter) | allreduce_frozen (gradients of all but the backbones)
  std::string config;  // configs/ file
  int world = 1, rank = 0, port = 0, threads = 1;
  int64_t clips = 8;   // global batch
};

// One rank's model (or gradient buffers), batch share, optimiser and reducer.
class DataParallelRig {
 public:
  explicit DataParallelRig(const RankJob& job) : job_(job), config_(config_of(job.config.c_str())) {
    at::set_num_threads(job.threads);
    torch::manual_seed(0);
    net_ = ImportanceNet(config_.model);
    net_->train();
    const bool frozen = job.kind == "allreduce_frozen";  // train.backbone_mode=frozen: heads only
    for (auto& p : net_->named_parameters())
      if (!frozen || !is_backbone(p.key())) params_.push_back(p.value());
    sgd_ = std::make_unique<torch::optim::SGD>(params_, torch::optim::SGDOptions(config_.train.lr).momentum(0.9));
    const int64_t t = config_.data.clip_length;
    local_ = job.clips / job.world + (job.rank < job.clips % job.world ? 1 : 0);
    if (job.kind == "step") {
      batch_ = random_batch(config_.model, local_, t, kObjects, false);
      labels_ = (torch::rand({local_, kObjects}) < 0.3).to(torch::kFloat);
    } else {
      for (auto& p : params_) p.mutable_grad() = torch::randn_like(p);
    }
    if (job.world > 1) {
      toi::train::WorldInfo w;
      w.size = job.world;
      w.rank = w.local_rank = job.rank;
      w.master_port = job.port;
      group_ = std::make_unique<toi::train::ProcessGroup>(w, toi::train::DistributedConfig{});
      reducer_ = std::make_unique<toi::train::GradientReducer>(*group_, params_, int64_t(25) << 20);
    }
  }
  void step() {
    if (job_.kind == "step") {
      sgd_->zero_grad();
      const auto out = net_->forward(batch_);
      const auto loss = toi::train::importance_loss(out.logits, labels_, batch_.valid, config_.train.focal_gamma,
                                                    config_.train.focal_alpha, job_.clips * kObjects);
      loss.total.backward();
    }
    std::vector<double> stats = {0, 0, 0, 0};
    if (reducer_) reducer_->reduce(stats, "benchmark step");
    if (job_.kind == "step") sgd_->step();
  }
  const toi::train::GradientReducer* reducer() const { return reducer_.get(); }
  int64_t gradient_bytes() const {
    int64_t b = 0;
    for (const auto& p : params_) b += static_cast<int64_t>(p.nbytes());
    return b;
  }

 private:
  RankJob job_;
  toi::ExperimentConfig config_;
  ImportanceNet net_{nullptr};
  std::vector<torch::Tensor> params_;
  std::unique_ptr<torch::optim::SGD> sgd_;
  int64_t local_ = 0;
  ClipBatch batch_;
  torch::Tensor labels_;
  std::unique_ptr<toi::train::ProcessGroup> group_;
  std::unique_ptr<toi::train::GradientReducer> reducer_;
};

std::vector<std::string> job_args(const RankJob& j) {
  return {"--toi-rank=" + std::to_string(j.rank), j.kind, j.config, std::to_string(j.world),
          std::to_string(j.port), std::to_string(j.threads), std::to_string(j.clips)};
}

RankJob job_from_args(char** argv) {
  RankJob j;
  j.rank = std::atoi(argv[1] + std::strlen("--toi-rank="));
  j.kind = argv[2];
  j.config = argv[3];
  j.world = std::atoi(argv[4]);
  j.port = std::atoi(argv[5]);
  j.threads = std::atoi(argv[6]);
  j.clips = std::atoll(argv[7]);
  return j;
}

// Ranks 1 .. W-1 of `job`, as child processes of this program; joined by the destructor.
class Helpers {
 public:
  explicit Helpers(RankJob job) {
    for (int r = 1; r < job.world; ++r) {
      job.rank = r;
      std::vector<std::string> args = job_args(job);
      args.insert(args.begin(), "/proc/self/exe");
      std::vector<char*> argv;
      for (auto& a : args) argv.push_back(a.data());
      argv.push_back(nullptr);
      const pid_t pid = fork();
      if (pid == 0) {
        execv(argv[0], argv.data());
        _exit(127);
      }
      pids_.push_back(pid);
    }
  }
  ~Helpers() {
    for (pid_t p : pids_) waitpid(p, nullptr, 0);
  }

 private:
  std::vector<pid_t> pids_;
};

// args: ranks W, threads per rank; the global batch is `clips`.
void data_parallel(benchmark::State& state, const char* kind, const char* file, int64_t clips) {
  RankJob job;
  job.kind = kind;
  job.config = file;
  job.world = static_cast<int>(state.range(0));
  job.threads = static_cast<int>(state.range(1));
  job.clips = clips;
  job.port = toi::train::free_loopback_port();
  Helpers helpers(job);
  DataParallelRig rig(job);
  for (int i = 0; i < kDpWarmup; ++i) rig.step();
  const double before = rig.reducer() ? rig.reducer()->seconds() : 0.0;
  for (auto _ : state) rig.step();
  const double allreduce = rig.reducer() ? rig.reducer()->seconds() - before : 0.0;
  const double steps = static_cast<double>(state.iterations());
  state.counters["clips_per_s"] = benchmark::Counter(static_cast<double>(clips), benchmark::Counter::kIsIterationInvariantRate);
  state.counters["allreduce_ms"] = 1e3 * allreduce / steps;
  state.counters["allreduce_MB"] = rig.reducer() ? rig.reducer()->bytes_per_step() / 1e6 : 0.0;
  state.counters["buckets"] = rig.reducer() ? rig.reducer()->buckets() : 0;
  state.counters["gradient_MB"] = rig.gradient_bytes() / 1e6;
  state.counters["ranks"] = job.world;
}

void BM_DataParallelStepTiny(benchmark::State& state) { data_parallel(state, "step", "tiny.yaml", 8); }
BENCHMARK(BM_DataParallelStepTiny)->ArgNames({"ranks", "threads"})->Args({1, 1})->Args({1, 2})->Args({2, 1})
    ->Unit(benchmark::kMillisecond)->UseRealTime()->Iterations(kDpSteps);
void BM_GradientAllReduceTiny(benchmark::State& state) { data_parallel(state, "allreduce", "tiny.yaml", 8); }
BENCHMARK(BM_GradientAllReduceTiny)->ArgNames({"ranks", "threads"})->Args({2, 1})
    ->Unit(benchmark::kMillisecond)->UseRealTime()->Iterations(kDpSteps);
void BM_GradientAllReducePaperFrozen(benchmark::State& state) { data_parallel(state, "allreduce_frozen", "paper.yaml", 8); }
BENCHMARK(BM_GradientAllReducePaperFrozen)->ArgNames({"ranks", "threads"})->Args({2, 1})
    ->Unit(benchmark::kMillisecond)->UseRealTime()->Iterations(kDpSteps);

}  // namespace

int main(int argc, char** argv) {
  if (argc >= 8 && std::strncmp(argv[1], "--toi-rank=", 11) == 0) {  // a helper rank
    DataParallelRig rig(job_from_args(argv));
    for (int i = 0; i < kDpWarmup + kDpSteps; ++i) rig.step();
    return 0;
  }
  at::set_num_threads(2);
  return toi::bench::run_benchmarks(argc, argv, {{"torch_threads", std::to_string(at::get_num_threads())}});
}
