// `toi bench` (src/infer/bench.h): its report carries what a reader needs to judge a figure
// (commit, CPU, the machine's measured rate, the FLOPs of each stage), and its streaming scores
// equal the clip model's.
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "core/error.h"
#include "infer/bench.h"
#include "model/int8_backbone.h"
#include "model/machine.h"
#include "model/model_info.h"
#include "model/packed_linear.h"
#include "stream_fixture.h"

namespace toi::infer {
namespace {

// A quick benchmark: N objects, `frames` measured frames, no warm-up, small frames.
BenchOptions quick_options(int objects, int frames) {
  BenchOptions options;
  options.objects = {objects};
  options.frames = frames;
  options.warmup = 0;
  options.clip_repetitions = 1;
  options.width = 320;
  options.height = 120;
  return options;
}

TEST(Bench, ReportsMachineRateStageFlopsAndStreamingEqualsTheClip) {
  ExperimentConfig config = test::tiny_config();
  const BenchOptions options = quick_options(3, 2);
  const BenchReport report = run_bench(config, options, /*progress=*/false);
  ASSERT_EQ(report.results.size(), 1u);
  const BenchResult& r = report.results[0];
  EXPECT_LT(r.max_abs_diff, 1e-4);
  EXPECT_EQ(r.stream_ms.count, 2);
  EXPECT_GT(report.machine.sgemm_gflops, 1.0);
  EXPECT_GT(report.machine.conv3x3_gflops, 1.0);

  // Stage FLOPs: one backbone image each, the new frame's share of the LSTM projection, and the
  // rest of the clip's FLOPs in the heads.
  const double image = 2.0 * model::resnet18_macs(config.model.backbone_width, config.model.input_size);
  EXPECT_DOUBLE_EQ(r.flops.frame_backbone, image);
  EXPECT_DOUBLE_EQ(r.flops.flow_backbone, image);
  const int t = config.data.clip_length;
  const double images = 2.0 * t + (r.flops.semantic_backbone > 0 ? 1.0 : 0.0);
  EXPECT_NEAR(r.flops.clip, images * image + t * r.flops.lstm + r.flops.heads, 1e-6 * r.flops.clip);
  EXPECT_GT(r.flops.heads, 0);

  const auto doc = nlohmann::json::parse(bench_json(report));
  EXPECT_TRUE(doc.contains("commit"));
  EXPECT_FALSE(doc.at("cpu").get<std::string>().empty());
  EXPECT_GT(doc.at("machine_gflops").at("sgemm").get<double>(), 1.0);
  EXPECT_GT(doc.at("results")[0].at("stages_gflop").at("heads").get<double>(), 0.0);
  // Each arithmetic stage's share of the in-process rate of its precision (fp32 here).
  const auto& share = doc.at("results")[0].at("stages_share");
  for (const char* stage : {"frame_backbone", "flow_backbone", "lstm", "heads"}) {
    EXPECT_GT(share.at(stage).get<double>(), 0.0) << stage;
    EXPECT_EQ(doc.at("results")[0].at("stages_precision").at(stage), "fp32") << stage;
  }
  EXPECT_DOUBLE_EQ(share.at("heads").get<double>(),
                   stage_share(report.machine, "fp32", false, r.flops.heads, r.stages.heads_ms));
  EXPECT_EQ(doc.at("results")[0].at("lstm_precision"), "fp32");
  const std::string table = bench_table(report);
  // The roofline: the LSTM projection's weights are its FLOPs over 2 N (a linear map); its share
  // is the larger of the compute share and the read floor over the time taken.
  EXPECT_GT(report.machine.read_gbps, 0.1);
  const int64_t h = config.model.hidden, in = 8 * config.model.backbone_width * config.model.roi_size * config.model.roi_size;
  EXPECT_DOUBLE_EQ(r.flops.lstm_weights, 2.0 * 4 * h * in);  // two streams of [4 H, C R R]
  const auto& roofline = doc.at("results")[0].at("stages_roofline_share");
  for (const char* stage : {"lstm", "heads"})
    EXPECT_GE(roofline.at(stage).get<double>(), share.at(stage).get<double>()) << stage;
  // The heads against their floor part by part (all fp32 here): the same FLOPs at the SGEMM rate,
  // the OIE's products no faster than their weights read.
  const HeadsFloor floor = heads_floor(report.machine, r.flops.heads_parts, "fp32");
  EXPECT_DOUBLE_EQ(roofline.at("heads").get<double>(), floor.ms / r.stages.heads_ms);
  EXPECT_NEAR(doc.at("results")[0].at("heads_floor").at("ms").get<double>(), floor.ms, 1e-12);
  EXPECT_NE(table.find("heads floor"), std::string::npos) << table;
  const double read_ms = r.flops.lstm_weights * 4 / 1e6 / report.machine.read_gbps;
  EXPECT_DOUBLE_EQ(roofline.at("lstm").get<double>(),
                   std::max(share.at("lstm").get<double>(), read_ms / r.stages.lstm_ms));
  EXPECT_NE(table.find("against the roofline"), std::string::npos) << table;
  EXPECT_NE(table.find("share of the in-process rate of its precision"), std::string::npos) << table;
}

// The heads' floor: each kind of part at the rate of the precision it runs in; a read-bound part
// no faster than its weights at the read rate.
TEST(Bench, HeadsFloorTakesEachPartAtItsPrecisionsRate) {
  model::MachineRate m;
  m.sgemm_gflops = 100;
  m.bf16_gemm_gflops = 200;
  m.int8_conv3x3_gops = 400;
  m.read_gbps = 10;
  const std::vector<model::HeadsPart> parts{
      {"products", 4e9}, {"attention", 2e9}, {"read", 0.4e9, 100e6}, {"recurrence", 1e9}, {"small", 1e8}};
  const HeadsFloor fp32 = heads_floor(m, parts, "fp32");
  // 4e9 + 2e9 + 1e9 + 1e8 FLOPs at 100 GFLOP/s: 71 ms; the read part 400 MB at 10 GB/s: 40 ms.
  EXPECT_NEAR(fp32.ms, 71.0 + 40.0, 1e-9);
  const HeadsFloor int8 = heads_floor(m, parts, "int8");
  const double small = model::cpu_has_native_bf16() ? 200 : 100;  // attention and recurrence
  const double read_bytes = model::memory_bound_precision(model::LinearPrecision::kInt8) == model::LinearPrecision::kInt8
                                ? 100e6 : 200e6;
  EXPECT_NEAR(int8.ms, 4e9 / 400e6 + (2e9 + 1e9) / (small * 1e6) + read_bytes / 10e6 + 1e8 / 100e6, 1e-9);
  EXPECT_EQ(int8.precisions[0].second, "int8");
  EXPECT_EQ(int8.precisions[4].second, "fp32");
  EXPECT_EQ(heads_floor(m, parts, "bf16").precisions[2].second, "bf16");
}

// Precisions side by side on the same weights: int8 backbones (calibrated on the stream) keep the
// streaming scores equal to the clip model's in int8, and the report says what ran.
TEST(Bench, RunsPrecisionsSideBySide) {
  ExperimentConfig config = test::tiny_config();
  BenchOptions options = quick_options(2, 1);
  options.precisions = {"fp32", "int8", "fp32"};
  const BenchReport report = run_bench(config, options, /*progress=*/false);
  ASSERT_EQ(report.results.size(), 2u);
  EXPECT_EQ(report.results[0].precision, "fp32");
  EXPECT_EQ(report.results[0].backbone_precision, "fp32");
  EXPECT_EQ(report.results[1].backbone_precision, "int8");
  EXPECT_LT(report.results[1].max_abs_diff, 5e-2);
  EXPECT_GT(report.machine.int8_conv3x3_gops, 1.0);
  // The int8 row's LSTM projection as model.precision=int8 runs it on this CPU for a new frame:
  // int8 where the few-row VNNI kernel applies, else bf16 on native bf16, else int8 with VNNI.
  const char* lstm = model::few_row_int8_applies(model::kFewRows) ? "int8"
                     : model::cpu_has_native_bf16()              ? "bf16"
                     : model::int8_full_range()                  ? "int8"
                                                                 : "fp32";
  EXPECT_EQ(report.results[1].lstm_precision, lstm);
  EXPECT_FALSE(report.cpu_class.empty());
  const auto doc = nlohmann::json::parse(bench_json(report));
  EXPECT_EQ(doc.at("results")[1].at("precision").get<std::string>(), "int8");
  EXPECT_GT(doc.at("results")[0].at("gflop_per_frame").get<double>(), 0.0);
  EXPECT_THROW(run_bench(config, [&] { auto o = options; o.precisions = {"fp64"}; return o; }(), false), Error);
}

}  // namespace
}  // namespace toi::infer
