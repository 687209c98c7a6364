// Frozen backbones on a real pipeline (toi synth -> toi prepare at 64 x 64): the cached maps give
// the same scores as recomputing them from the images (1e-5), each frame's map is computed once,
// the fp16 disk cache round-trips, training in both backbone modes runs end to end, and two
// data-parallel ranks keep a disk cache each and end where one process ends.
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <filesystem>
#include <memory>
#include <set>

#include "core/error.h"
#include "core/fs.h"
#include "core/text.h"
#include "data/dataset.h"
#include "model/importance_net.h"
#include "prep/cache.h"
#include "prep/prepare.h"
#include "synth/generate.h"
#include "test_util.h"
#include "run/backbone_cache.h"
#include "run/batch_builder.h"
#include "train/calibrate.h"
#include "train/evaluate_run.h"
#include "run/int8_calibration.h"
#include "model/machine.h"
#include "train/run_data.h"
#include "run/scoring.h"
#include "train/trainer.h"
#include "toi_process.h"
#include "train_fixtures.h"

namespace toi::train {
namespace {

class Frozen : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    at::set_num_threads(2);
    dir_ = new test::TempDir();
    config_ = new ExperimentConfig(test::tiny_image_config());
    config_->data.test_drives = {"0002"};
    test::prepared_synth_set(dir_->str(), *config_);
  }
  static void TearDownTestSuite() {
    delete dir_;
    delete config_;
  }
  static DataSources sources() {
    return {*dir_ / "synth/annotations/toi", *dir_ / "synth/raw", *dir_ / "cache"};
  }
  static test::TempDir* dir_;
  static ExperimentConfig* config_;
};
test::TempDir* Frozen::dir_ = nullptr;
ExperimentConfig* Frozen::config_ = nullptr;

TEST_F(Frozen, CachedMapsGiveTheScoresOfRecomputedOnes) {
  const RunData data = load_run_data(*config_, sources());
  ASSERT_GE(data.test_clips.size(), 4u);
  torch::manual_seed(1);
  model::ImportanceNet net(config_->model);
  net->eval();
  run::BatchBuilder builder(config_->model, data.drives, data.cache.get());
  const run::InputNeeds needs = run::input_needs(net);
  ASSERT_TRUE(needs.frames);
  ASSERT_TRUE(needs.semantic);
  const std::vector<const data::Clip*> clips = {&data.test_clips[0], &data.test_clips[1],
                                                &data.test_clips[2], &data.test_clips[3]};
  torch::NoGradGuard no_grad;
  // Recomputed: the network runs its backbones on the images.
  const run::TrainBatch with_images = builder.build(clips, needs);
  const auto direct = net->forward(with_images.inputs).scores;
  // Cached: maps through the BackboneMapCache, images absent.
  run::BackboneMapCache cache(net, builder, {});
  run::TrainBatch with_maps = builder.build(clips, run::InputNeeds{});
  cache.fill(with_maps, clips, needs);
  EXPECT_FALSE(with_maps.inputs.frames.defined());
  const auto cached = net->forward(with_maps.inputs).scores;
  EXPECT_LE((direct - cached).abs().max().item<double>(), 1e-5);
  // Consecutive clips share T - 1 frames: each (frame, stream) is computed once.
  std::set<std::pair<std::string, int>> frames;
  for (const auto* c : clips)
    for (int f : c->frames) frames.insert({c->drive_id, f});
  EXPECT_EQ(cache.stats().computed, static_cast<int64_t>(2 * frames.size() + clips.size()));
  cache.fill(with_maps, clips, needs);  // again: all from memory
  EXPECT_EQ(cache.stats().computed, static_cast<int64_t>(2 * frames.size() + clips.size()));
  // Scoring through score_clips gives the same numbers.
  run::ScoringOptions options;
  options.progress = false;
  options.batch_size = 3;
  const auto scored = run::score_clips(net, builder, clips, &cache, options);
  ASSERT_EQ(static_cast<int64_t>(scored.size()), with_images.num_objects());
  size_t k = 0;
  for (size_t b = 0; b < clips.size(); ++b)
    for (size_t n = 0; n < clips[b]->objects.size(); ++n, ++k)
      EXPECT_NEAR(scored[k].score, direct[b][n].item<double>(), 1e-5);
}

TEST_F(Frozen, DiskCacheRoundTripsAndIsKeyedByWeights) {
  const RunData data = load_run_data(*config_, sources());
  torch::manual_seed(2);
  model::ImportanceNet net(config_->model);
  net->eval();
  run::BatchBuilder builder(config_->model, data.drives, data.cache.get());
  const run::InputNeeds needs = run::input_needs(net);
  const std::vector<const data::Clip*> clips = {&data.test_clips[0], &data.test_clips[1]};
  run::BackboneCacheOptions options;
  options.disk_dir = *dir_ / "maps";
  torch::NoGradGuard no_grad;
  run::BackboneMapCache first(net, builder, options);
  run::TrainBatch a = builder.build(clips, run::InputNeeds{});
  first.fill(a, clips, needs);
  EXPECT_GT(first.stats().computed, 0);
  // A second cache (a resumed run) reads every map from disk: the same fp16-rounded values.
  run::BackboneMapCache second(net, builder, options);
  run::TrainBatch b = builder.build(clips, run::InputNeeds{});
  second.fill(b, clips, needs);
  EXPECT_EQ(second.stats().computed, 0);
  EXPECT_EQ(second.stats().disk_hits, first.stats().computed);
  EXPECT_TRUE(torch::equal(a.inputs.frame_maps, b.inputs.frame_maps));
  EXPECT_TRUE(torch::equal(a.inputs.semantic_maps, b.inputs.semantic_maps));
  // fp16 storage: close to the fp32 maps.
  const auto exact = net->backbone_maps(model::BackboneKind::kFrame,
                                        builder.image(clips[0]->drive_id, clips[0]->frames[0],
                                                      model::BackboneKind::kFrame)
                                            .unsqueeze(0))[0];
  const auto stored = a.inputs.frame_maps[0][0];
  EXPECT_LE((exact - stored).abs().max().item<double>(),
            1e-3 * (1.0 + exact.abs().max().item<double>()));
  // Other weights: another folder, nothing reused.
  torch::manual_seed(3);
  model::ImportanceNet other(config_->model);
  other->eval();
  run::BackboneMapCache third(other, builder, options);
  EXPECT_NE(third.weights_hash(), first.weights_hash());
  // A truncated map file is an error, not garbage.
  const std::string bad = *dir_ / "bad.f16";
  run::write_map_file(bad, torch::ones({2, 2, 2}));
  const std::string bytes = read_file(bad);
  atomic_write(bad, bytes.substr(0, bytes.size() - 3));
  EXPECT_THROW(run::read_map_file(bad), Error);
}

TEST_F(Frozen, TrainsAndEvaluatesInBothBackboneModes) {
  for (const std::string mode : {"frozen", "finetune"}) {
    ExperimentConfig config = *config_;
    config.train.backbone_mode = mode;
    config.train.feature_cache = mode == "frozen" ? "disk" : "memory";
    config.train.epochs = 1;
    config.train.batch_size = 4;
    TrainRequest request;
    request.sources = sources();
    request.run_dir = *dir_ / ("run_" + mode);
    TrainHooks hooks;
    hooks.progress = false;
    hooks.handle_signals = false;
    const auto result = run_training(config, request, hooks);
    ASSERT_EQ(result.history.size(), 1u) << mode;
    EXPECT_TRUE(std::isfinite(result.history[0].train_loss)) << mode;
    EXPECT_TRUE(result.history[0].evaluated);
    if (mode == "frozen") {
      EXPECT_TRUE(std::filesystem::is_directory(request.run_dir + "/backbone_maps"));
    }
    EvalRequest eval;
    eval.run_dir = request.run_dir;
    eval.sources = sources();
    eval.progress = false;
    const auto scored = evaluate_run(run_config(request.run_dir, {}), eval);
    EXPECT_EQ(scored.evaluation.overall.objects, result.history[0].test.objects) << mode;
    // Frozen: the trainer's and the evaluation's scores agree (same maps from disk).
    EXPECT_NEAR(scored.evaluation.overall.accuracy, result.history[0].test.accuracy, 1e-12);
    // A synthetic set: the metrics per rule group of its side files, in metrics.json too.
    ASSERT_FALSE(scored.evaluation.per_rule.empty()) << mode;
    int64_t positives = 0;
    for (const auto& r : scored.evaluation.per_rule) {
      positives += r.metrics.positives;
      EXPECT_EQ(r.metrics.objects - r.metrics.positives,
                scored.evaluation.overall.objects - scored.evaluation.overall.positives) << r.rule;
    }
    EXPECT_EQ(positives, scored.evaluation.overall.positives) << "every important label has its rule";
    const std::string json = read_file(scored.out_dir + "/metrics.json");
    EXPECT_NE(json.find("\"per_rule\""), std::string::npos);
    EXPECT_NE(read_file(scored.out_dir + "/report.md").find("## Per rule"), std::string::npos);
  }
}

// toi calibrate (train/calibrate.h): the int8 calibration of a trained frozen run is
// deterministic, bound to its weights, and its int8 scores stay close to fp32; training with
// train.autocast=bf16 (where the CPU has AVX-512) runs and learns the same task.
TEST_F(Frozen, CalibratesInt8BackbonesAndScoresCloseToFp32) {
  ExperimentConfig config = *config_;
  config.train.backbone_mode = "frozen";
  config.train.epochs = 1;
  config.train.batch_size = 4;
  config.train.autocast = model::cpu_has_bf16_kernels() ? "bf16" : "fp32";
  TrainRequest request;
  request.sources = sources();
  request.run_dir = *dir_ / "run_int8";
  TrainHooks hooks;
  hooks.progress = false;
  hooks.handle_signals = false;
  const auto trained = run_training(config, request, hooks);
  EXPECT_TRUE(std::isfinite(trained.history.at(0).train_loss));

  CalibrateRequest calibrate;
  calibrate.run_dir = request.run_dir;
  calibrate.sources = sources();
  calibrate.frames = 6;
  calibrate.check = "test";
  const ExperimentConfig run = run_config(request.run_dir, {});
  const CalibrateSummary first = calibrate_run(run, calibrate);
  const std::string bytes = read_file(first.path);
  calibrate.check.clear();
  calibrate_run(run, calibrate);
  EXPECT_EQ(read_file(first.path), bytes) << "calibration is deterministic";
  EXPECT_EQ(first.backbones, 3);
  EXPECT_EQ(first.images, 6);
  ASSERT_TRUE(first.check.has_value());
  EXPECT_GT(first.check->objects, 0);
  EXPECT_LT(first.check->max_score_deviation, 0.1) << check_json(*first.check);
  EXPECT_LT(std::abs(first.check->ap_int8 - first.check->ap_fp32), 0.05) << check_json(*first.check);
  EXPECT_LE(first.check->difference_ci.lo, first.check->ap_int8 - first.check->ap_fp32);

  // Scored in int8 through `toi eval --set model.precision=int8`.
  EvalRequest eval;
  eval.run_dir = request.run_dir;
  eval.sources = sources();
  eval.progress = false;
  eval.write_outputs = false;
  const auto int8 = evaluate_run(run_config(request.run_dir, {"model.precision=int8"}), eval);
  EXPECT_NEAR(int8.evaluation.overall.ap, first.check->ap_int8, 1e-12);

  // A calibration of other weights is refused, as is a missing one.
  auto j = nlohmann::json::parse(bytes);
  j["backbone_parameters"] = "0000000000000000";
  atomic_write(first.path, j.dump());
  auto message = [&] {
    try {
      evaluate_run(run_config(request.run_dir, {"model.precision=int8"}), eval);
    } catch (const Error& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_NE(message().find("recalibrate"), std::string::npos) << message();
  std::filesystem::remove(first.path);
  EXPECT_NE(message().find("toi calibrate"), std::string::npos) << message();
  EXPECT_NE(message().find("int8_calibration.json"), std::string::npos) << message();
}

TEST_F(Frozen, TwoRanksKeepADiskCacheEachAndEndWithTheWeightsOfOneRank) {
  ExperimentConfig config = *config_;
  config.train.backbone_mode = "frozen";
  config.train.feature_cache = "disk";
  config.train.epochs = 1;
  config.train.batch_size = 4;
  config.train.threads = 1;
  config.train.distributed.timeout_s = 60;
  const std::string file = *dir_ / "frozen_dp.yaml";
  atomic_write(file, to_yaml(config));
  auto args = [&](const std::string& run) {
    return std::vector<std::string>{"train", "--config", file, "--annotations", *dir_ / "synth/annotations/toi",
                                    "--raw", *dir_ / "synth/raw", "--cache", *dir_ / "cache",
                                    "--out", *dir_ / run, "--quiet"};
  };
  ASSERT_EQ(test::run_toi(args("dp1")), 0);
  auto two = args("dp2");
  two.insert(two.end(), {"--nproc", "2"});
  ASSERT_EQ(test::run_toi(two), 0);
  for (const char* rank : {"rank0", "rank1"})
    EXPECT_TRUE(std::filesystem::is_directory(*dir_ / "dp2/backbone_maps/" + rank)) << rank;
  EXPECT_LE(test::checkpoint_max_abs_diff(*dir_ / "dp1/checkpoint.pt", *dir_ / "dp2/checkpoint.pt",
                                          config.model),
            1e-5);
}

}  // namespace
}  // namespace toi::train
