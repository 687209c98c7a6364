// Speed of the online tracker per frame at 10 / 50 / 200 detections a frame (one core):
//   track_bench --benchmark_repetitions=5 --benchmark_out=track.json --benchmark_out_format=json
// The scene: objects moving at constant velocity over a 1242 x 375 frame (KITTI's size), each
// detected with box jitter, 10 % of them missed per frame and one false positive in ten boxes,
// scores spread over [0.1, 1] so both associations run. A stream of 600 frames is replayed in a
// loop (the tracker restarts at its end); items_per_second is frames per second.
// first_search_keys:1 rows run the tracker as the first leave-one-sequence-out search left it.
#include <benchmark/benchmark.h>

#include <random>

#include "bench_context.h"
#include "track/tracker.h"

namespace toi::track {
namespace {

std::vector<std::vector<data::Detection>> make_stream(int objects, int frames, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> ux(0, 1242), uy(120, 300), uv(-4, 4), uh(20, 120), u01(0, 1);
  std::normal_distribution<float> jitter(0, 1.5f);
  struct Object { float x, y, vx, vy, h; };
  std::vector<Object> world(objects);
  for (auto& o : world) o = {ux(rng), uy(rng), uv(rng), uv(rng) / 4, uh(rng)};
  std::vector<std::vector<data::Detection>> stream(frames);
  for (int f = 0; f < frames; ++f) {
    for (auto& o : world) {
      o.x += o.vx, o.y += o.vy;
      if (o.x < 0 || o.x > 1242) o.vx = -o.vx;
      if (o.y < 100 || o.y > 320) o.vy = -o.vy;
      if (u01(rng) < 0.1f) continue;  // missed
      const float w = 0.6f * o.h;
      stream[f].push_back({f, data::Box{o.x + jitter(rng), o.y + jitter(rng), o.x + w + jitter(rng), o.y + o.h + jitter(rng)},
                           0.1 + 0.9 * u01(rng), ""});
    }
    for (int k = 0; k < objects / 10; ++k) {  // false positives
      const float x = ux(rng), y = uy(rng), h = uh(rng);
      stream[f].push_back({f, data::Box{x, y, x + 0.6f * h, y + h}, 0.1 + 0.5 * u01(rng), ""});
    }
  }
  return stream;
}

// The tracker with its defaults (range(1) = 0), or with the keys of the second selection put
// back to the first search's values (range(1) = 1: no report threshold, ByteTrack's aspect
// noise, min_hits 5): the A/B of that change in one run.
TrackConfig bench_config(bool first_search) {
  TrackConfig c;
  if (first_search) c.report_quantile = 0, c.aspect_noise = 0.01, c.min_hits = 5;
  return c;
}

void BM_TrackerFrame(benchmark::State& state) {
  const int objects = static_cast<int>(state.range(0));
  const auto stream = make_stream(objects, 600, 7);
  Tracker tracker{bench_config(state.range(1) != 0)};
  size_t f = 0;
  for (auto _ : state) {
    if (f == stream.size()) tracker.reset(), f = 0;
    benchmark::DoNotOptimize(tracker.update(stream[f++]));
  }
  state.SetItemsProcessed(state.iterations());
  size_t boxes = 0;
  for (const auto& frame : stream) boxes += frame.size();
  state.counters["detections_per_frame"] = static_cast<double>(boxes) / stream.size();
}
BENCHMARK(BM_TrackerFrame)
    ->ArgsProduct({{10, 50, 200}, {0, 1}})
    ->ArgNames({"objects", "first_search_keys"})
    ->Unit(benchmark::kMicrosecond);

}  // namespace
}  // namespace toi::track

int main(int argc, char** argv) { return toi::bench::run_benchmarks(argc, argv); }
