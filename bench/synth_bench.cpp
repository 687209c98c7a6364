// Speed of the synthetic world, per frame: simulation step, rendering, PNG encoding.
//   synth_bench --benchmark_repetitions=5 --benchmark_out=synth.json --benchmark_out_format=json
// A default set (28 drives x 350 frames, 2 threads over drives) costs about
// 9800 / 2 x (step + render + encode + label) seconds of wall time on an idle machine.
#include <benchmark/benchmark.h>
#include <opencv2/imgcodecs.hpp>

#include "synth/labels.h"
#include "synth/render.h"
#include "synth/sim.h"

namespace toi::synth {
namespace {

struct World {
  SynthConfig config;
  City city{hash3(1, 1), 1200};
  DriveSim sim{city, config, hash3(1, 2), 400};
  World() {
    for (int i = 0; i < 30; ++i) sim.step();  // a populated street
  }
};

void BM_SimStep(benchmark::State& state) {
  World w;
  for (auto _ : state) w.sim.step();
}
BENCHMARK(BM_SimStep)->Unit(benchmark::kMicrosecond);

void BM_RenderFrame(benchmark::State& state) {
  World w;
  const bool faces = state.range(0) != 0;
  for (auto _ : state) {
    Frame f = render_frame(w.city, Camera::at(w.sim.ego()), w.sim.agents(), faces);
    benchmark::DoNotOptimize(f.colour.data);
  }
}
BENCHMARK(BM_RenderFrame)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond);

void BM_LabelsOfFrame(benchmark::State& state) {
  World w;
  for (auto _ : state) {
    int important = 0;
    for (const auto& a : w.sim.agents()) important += decide_label(w.sim.facts(a), w.sim.ego_facts(), w.config.rules).label;
    benchmark::DoNotOptimize(important);
  }
}
BENCHMARK(BM_LabelsOfFrame)->Unit(benchmark::kMicrosecond);

void BM_EncodePng(benchmark::State& state) {
  World w;
  const Frame f = render_frame(w.city, Camera::at(w.sim.ego()), w.sim.agents(), false);
  std::vector<uint8_t> bytes;
  for (auto _ : state) {
    cv::imencode(".png", f.colour, bytes, {cv::IMWRITE_PNG_COMPRESSION, static_cast<int>(state.range(0))});
    benchmark::DoNotOptimize(bytes.data());
  }
}
BENCHMARK(BM_EncodePng)->Arg(1)->Arg(3)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace toi::synth

BENCHMARK_MAIN();
