// The streaming estimator equals the from-scratch clip model (ImportanceNet::forward on the clip
// data::build_clip makes, through train's batch builder) over a whole drive with objects that
// appear, disappear, pause and come back, degenerate boxes and a frame without objects.
#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <deque>
#include <tuple>

#include "core/error.h"
#include "data/dataset.h"
#include "eval/smoothing.h"
#include "infer/run.h"
#include "infer/streaming_estimator.h"
#include "prep/flow.h"
#include "prep/lanes.h"
#include "prep/semantic.h"
#include "stream_fixture.h"
#include "run/batch_builder.h"

namespace toi::infer {
namespace {

constexpr int kStreamFrames = 20;

// L of frame f: two straight lanes drifting with f (given to both paths).
prep::FrameLanes frame_lanes(int f, const prep::LaneConfig& config) {
  std::vector<prep::Polyline> lanes{{{0.2f + 0.005f * f, 1.0f}, {0.45f, 0.55f}}, {{0.85f - 0.004f * f, 1.0f}, {0.6f, 0.55f}}};
  return prep::resample_lanes(lanes, config);
}

cv::Mat semantic_image(int f, const std::vector<TrackedBox>& boxes, int size) {
  cv::Mat coloured = prep::colour_labels(test::drive_labels(f, boxes), "test"), out;
  cv::resize(coloured, out, cv::Size(size, size), 0, 0, cv::INTER_NEAREST);
  return out;
}

// Frame f of three boxes moving apart, with its RGB and semantic images at input size `size`.
StreamFrame moving_frame(int f, int size) {
  StreamFrame in;
  in.objects = {{1, {10.f + f, 10, 40.f + f, 30}, -1}, {2, {60, 20, 90, 50}, -1}, {3, {5, 40, 30, 60.f - f}, -1}};
  in.rgb = test::drive_frame(f, in.objects);
  in.semantic = semantic_image(f, in.objects, size);
  return in;
}

// Frames 0..count-1 of moving_frame pushed into each estimator: per estimator, its results.
std::vector<std::vector<FrameResult>> push_moving_frames(const std::vector<StreamingEstimator*>& estimators, int count,
                                                         int size) {
  std::vector<std::vector<FrameResult>> out(estimators.size());
  for (int f = 0; f < count; ++f) {
    const StreamFrame in = moving_frame(f, size);
    for (size_t e = 0; e < estimators.size(); ++e) out[e].push_back(estimators[e]->push(in));
  }
  return out;
}

// The largest |score a - score b| over two estimators' results of the same frames, which must
// hold the same objects in the same order with finite scores.
double worst_score_gap(const std::vector<FrameResult>& a, const std::vector<FrameResult>& b) {
  double worst = 0;
  for (size_t f = 0; f < a.size(); ++f) {
    EXPECT_EQ(a[f].objects.size(), b[f].objects.size()) << "frame " << f;
    for (size_t k = 0; k < std::min(a[f].objects.size(), b[f].objects.size()); ++k) {
      EXPECT_EQ(a[f].objects[k].track_id, b[f].objects[k].track_id);
      EXPECT_TRUE(std::isfinite(b[f].objects[k].score));
      worst = std::max(worst, std::abs(static_cast<double>(a[f].objects[k].score) - b[f].objects[k].score));
    }
  }
  return worst;
}

struct Variant {
  const char* name;
  void (*apply)(ExperimentConfig&);
};

class StreamingEqualsClip : public ::testing::TestWithParam<Variant> {};

TEST_P(StreamingEqualsClip, OverAWholeDrive) {
  at::set_num_threads(2);
  ExperimentConfig config = test::tiny_config();
  GetParam().apply(config);
  torch::manual_seed(3);
  model::ImportanceNet net(config.model);
  net->eval();
  const int T = config.data.clip_length, S = config.model.input_size;
  const auto boxes = test::drive_boxes(kStreamFrames);

  // The whole drive as the data layer sees it (rows of every frame, also the future ones).
  data::Drive drive;
  drive.id = "0042";
  drive.annotation_file = "test";
  drive.image_width = test::kWidth;
  drive.image_height = test::kHeight;
  drive.num_frames = kStreamFrames;
  for (const auto& [f, list] : boxes)
    for (const auto& b : list) drive.rows.push_back({f, b.track_id, b.box, std::max(0, b.label)});
  for (int f = 0; f < kStreamFrames; ++f) drive.yaw_rate_deg_s.push_back(test::drive_yaw(f));
  const run::BatchBuilder builder(config.model, {drive}, nullptr);

  StreamingEstimator stream(net, config.data, config.prep, config.infer);
  prep::FlowEstimator reference_flow(config.prep.flow, S);
  std::vector<torch::Tensor> v_images, m_images;  // [3, S, S] per frame, computed independently
  int compared = 0, held = 0, skipped = 0;
  double worst = 0;
  for (int f = 0; f < kStreamFrames; ++f) {
    StreamFrame in;
    in.objects = boxes.at(f);
    in.rgb = test::drive_frame(f, in.objects);
    in.yaw_rate_deg_s = test::drive_yaw(f);
    in.lanes = frame_lanes(f, config.prep.lane);
    in.semantic = semantic_image(f, in.objects, S);
    const FrameResult r = stream.push(in);

    v_images.push_back(run::rgb_to_chw_float(prep::resize_frame(in.rgb, S)));
    const cv::Mat flow_ref = reference_flow.compute_image(f == 0 ? prep::resize_frame(in.rgb, S) : prep::resize_frame(test::drive_frame(f - 1, boxes.at(f - 1)), S),
                                                   prep::resize_frame(in.rgb, S));
    m_images.push_back(run::rgb_to_chw_float(f == 0 ? cv::Mat(S, S, CV_8UC3, cv::Scalar(0, 0, 0)) : flow_ref));
    ASSERT_TRUE(torch::equal(m_images.back(), run::rgb_to_chw_float(stream.last_flow_image()))) << "flow of frame " << f;
    EXPECT_EQ(r.frame, f);
    if (in.objects.empty()) {
      EXPECT_TRUE(r.objects.empty());
      continue;
    }

    // From scratch: the clip of frame f, the batch builder, ImportanceNet::forward.
    const data::Clip clip = data::build_clip(drive, f, config.data);
    skipped += clip.skipped_degenerate;
    ASSERT_EQ(r.objects.size(), clip.objects.size()) << "frame " << f;
    EXPECT_EQ(r.skipped_tracks.size(), static_cast<size_t>(clip.skipped_degenerate));
    if (clip.objects.empty()) continue;
    for (const auto& o : clip.objects)
      for (bool seen : o.observed) held += !seen;
    model::ClipBatch batch = builder.build({&clip}, run::InputNeeds{}).inputs;
    set_batch_lanes(batch, *in.lanes);
    std::vector<torch::Tensor> v, m;
    for (int frame : clip.frames) {
      v.push_back(v_images[frame]);
      m.push_back(m_images[frame]);
    }
    batch.frames = torch::stack(v).unsqueeze(0);
    batch.flows = torch::stack(m).unsqueeze(0);
    batch.semantic = run::rgb_to_chw_float(in.semantic).unsqueeze(0);
    model::ModelOutput out;
    {
      torch::NoGradGuard no_grad;
      out = net->forward(batch);
    }
    EXPECT_EQ(r.intention, out.intention[0].item<int64_t>()) << "frame " << f;
    EXPECT_DOUBLE_EQ(r.yaw_rate_deg_s, clip.yaw_rate_deg_s);
    for (size_t o = 0; o < clip.objects.size(); ++o) {
      EXPECT_EQ(r.objects[o].track_id, clip.objects[o].obj_id);
      const double diff = std::abs(r.objects[o].score - out.scores[0][o].item<double>());
      worst = std::max(worst, diff);
      EXPECT_LE(diff, 1e-4) << "frame " << f << " object " << clip.objects[o].obj_id;
      if (out.gate_p.defined()) {
        EXPECT_NEAR(r.objects[o].gate_p, out.gate_p[0][o].item<double>(), 1e-4);
        EXPECT_FLOAT_EQ(r.objects[o].gate_pc, out.gate_pc[0][o].item<float>());
      } else {
        EXPECT_LT(r.objects[o].gate_p, 0);
      }
      ++compared;
    }
    // After the ring is full, a new frame computes ROI features only for boxes it has not seen.
    if (f >= T) {
      EXPECT_LE(stream.last_times().roi_computed, static_cast<int>(clip.objects.size()) * T);
    }
  }
  EXPECT_GT(compared, 40);
  // A one-frame clip never holds a box; longer clips must exercise hold-nearest.
  if (T > 1) {
    EXPECT_GT(held, 10) << "the drive must hold boxes of tracks that appear / pause";
  }
  if (config.data.degenerate == "skip") {
    EXPECT_GT(skipped, 0);
  }
  std::cout << "[ " << GetParam().name << " ] " << compared << " scores, max |stream - clip| = " << worst << "\n";
}

INSTANTIATE_TEST_SUITE_P(
    Configs, StreamingEqualsClip,
    ::testing::Values(Variant{"full", [](ExperimentConfig&) {}},
                      Variant{"skip_degenerate", [](ExperimentConfig& c) { c.data.degenerate = "skip"; c.data.min_box_px = 2; }},
                      Variant{"no_semantics_T6", [](ExperimentConfig& c) { c.model.use_semantics = false; c.data.clip_length = 6; }},
                      Variant{"no_temporal", [](ExperimentConfig& c) { c.model.use_temporal = false; }},
                      Variant{"no_spatial_soft_gate", [](ExperimentConfig& c) { c.model.use_spatial = false; c.model.gate = "soft"; }},
                      Variant{"no_trg_align_T1", [](ExperimentConfig& c) { c.model.use_trg = false; c.model.roi_mode = "align"; c.data.clip_length = 1; }}),
    [](const auto& info) { return std::string(info.param.name); });

TEST(StreamingEstimator, NewFrameReusesCachedRoiFeatures) {
  ExperimentConfig config = test::tiny_config();
  model::ImportanceNet net(config.model);
  StreamingEstimator stream(net, config.data, config.prep, config.infer);
  const int T = config.data.clip_length;
  for (int f = 0; f < T + 2; ++f) {
    StreamFrame in;
    in.objects = {{1, {10.f + f, 10, 40.f + f, 30}, -1}, {2, {60, 20, 90, 50}, -1}};
    in.rgb = test::drive_frame(f, in.objects);
    in.semantic = semantic_image(f, in.objects, config.model.input_size);
    stream.push(in);
    if (f == 0) {
      EXPECT_EQ(stream.last_times().roi_computed, 2);  // one frame, repeated T times
    }
    if (f >= T) {
      EXPECT_EQ(stream.last_times().roi_computed, 2) << "only the new frame's two boxes";
    }
    const StageTimes& t = stream.last_times();  // the stages and the rest make up the push
    EXPECT_GE(t.other_ms, 0.0);
    EXPECT_NEAR(t.staged_ms() + t.other_ms, t.total_ms, 1e-6);
  }
  EXPECT_EQ(stream.frames_pushed(), T + 2);
  stream.reset();
  EXPECT_EQ(stream.frames_pushed(), 0);
}

// A track that ends leaves no cached state once its frames leave the window (ROI features and
// history), and when it returns its ROI features are computed afresh, T of them (its first box
// stands for the clip frames before it), while the other track still costs one box a frame.
TEST(StreamingEstimator, DropsTheStateOfAnEndedTrackAndRebuildsItWhenItReturns) {
  ExperimentConfig config = test::tiny_config();
  model::ImportanceNet net(config.model);
  StreamingEstimator stream(net, config.data, config.prep, config.infer);
  const int T = config.data.clip_length, back = 2 * T + 3;
  for (int f = 0; f <= back; ++f) {
    StreamFrame in;
    in.objects = {{1, {10.f + f, 10, 40.f + f, 30}, -1}};
    if (f < 3 || f == back) in.objects.push_back({2, {60.f + (f == back ? 7 : 0), 20, 90, 50}, -1});
    in.rgb = test::drive_frame(f, in.objects);
    in.semantic = semantic_image(f, in.objects, config.model.input_size);
    const FrameResult r = stream.push(in);
    if (f == back - 1) {
      EXPECT_EQ(stream.cached_rois(), static_cast<size_t>(T)) << "only track 1's box in each of the T slots";
      EXPECT_EQ(stream.tracks_held(), 1u) << "track 2's rows pruned from the history";
    }
    if (f == back) {
      EXPECT_EQ(stream.last_times().roi_computed, T + 1) << "track 2 afresh (T) + track 1's new box";
      EXPECT_EQ(stream.tracks_held(), 2u);
      EXPECT_EQ(r.objects.size(), 2u);
    }
  }
}

// model.smooth: the estimator smooths each track's score over its own past exactly as the batch
// smoother (eval/smoothing.h) does to the unsmoothed stream of the same weights.
TEST(StreamingEstimator, SmoothsEachTrackOverItsPastAsTheBatchSmootherDoes) {
  ExperimentConfig config = test::tiny_config();
  torch::manual_seed(3);
  model::ImportanceNet raw_net(config.model);
  config.model.smooth = 0.5;
  torch::manual_seed(3);
  model::ImportanceNet smooth_net(config.model);
  StreamingEstimator raw(raw_net, config.data, config.prep, config.infer);
  StreamingEstimator smoothed(smooth_net, config.data, config.prep, config.infer);
  eval::TrackScoreSmoother expected(0.5);
  int compared = 0;
  double moved = 0;
  for (int f = 0; f < 8; ++f) {
    StreamFrame in;
    in.objects = {{1, {10.f + 3 * f, 10, 40.f + 3 * f, 30}, -1}};
    if (f != 3) in.objects.push_back({2, {60, 20.f + f, 90, 50.f + f}, -1});  // track 2 misses frame 3
    in.rgb = test::drive_frame(f, in.objects);
    in.semantic = semantic_image(f, in.objects, config.model.input_size);
    const FrameResult a = raw.push(in), b = smoothed.push(in);
    ASSERT_EQ(a.objects.size(), b.objects.size());
    for (size_t i = 0; i < a.objects.size(); ++i) {
      const double want = expected.update("stream", a.objects[i].track_id, f, a.objects[i].score);
      EXPECT_NEAR(b.objects[i].score, want, 1e-6) << "frame " << f;
      moved = std::max(moved, std::abs(static_cast<double>(b.objects[i].score) - a.objects[i].score));
      ++compared;
    }
  }
  EXPECT_GT(compared, 10);
  EXPECT_GT(moved, 1e-4);  // the smoothing did something
}

// eval.calibration: an estimator made from a run with a score calibration maps every smoothed
// score through it (and `important` follows the calibrated score); the model is the same.
TEST(StreamingEstimator, MapsTheSmoothedScoresByTheRunsCalibration) {
  ExperimentConfig config = test::tiny_config();
  config.model.smooth = 0.5;
  torch::manual_seed(5);
  LoadedModel plain;
  plain.config = config;
  plain.net = model::ImportanceNet(config.model);
  plain.net->eval();
  LoadedModel calibrated = plain;
  calibrated.calibration = eval::ScoreCalibration{};
  calibrated.calibration->method = "platt";
  calibrated.calibration->a = 3.0;
  calibrated.calibration->b = 0.4;
  const auto a = make_estimator(plain), b = make_estimator(calibrated);
  int compared = 0;
  for (int f = 0; f < 5; ++f) {
    StreamFrame in;
    in.objects = {{1, {10.f + 3 * f, 10, 40.f + 3 * f, 30}, -1}, {2, {60, 20.f + f, 90, 50.f + f}, -1}};
    in.rgb = test::drive_frame(f, in.objects);
    in.semantic = semantic_image(f, in.objects, config.model.input_size);
    const FrameResult ra = a->push(in), rb = b->push(in);
    ASSERT_EQ(ra.objects.size(), rb.objects.size());
    for (size_t i = 0; i < ra.objects.size(); ++i) {
      const double want = calibrated.calibration->apply(ra.objects[i].score);
      EXPECT_NEAR(rb.objects[i].score, want, 1e-6) << "frame " << f;
      EXPECT_EQ(rb.objects[i].important, rb.objects[i].score >= 0.5f);
      ++compared;
    }
  }
  EXPECT_EQ(compared, 10);
}

// bf16 deployment mode (model.precision and infer.heads_precision bf16: the heads run on a bf16
// copy of the weights): the same objects, scores near the fp32 ones, on every frame.
TEST(StreamingEstimator, Bf16HeadsScoreCloseToFp32) {
  ExperimentConfig config = test::tiny_config();
  torch::manual_seed(3);
  model::ImportanceNet net(config.model);
  ExperimentConfig bf16 = config;
  bf16.model.precision = "bf16";
  bf16.infer.heads_precision = "bf16";
  StreamingEstimator exact(net, config.data, config.prep, config.infer);
  StreamingEstimator fast(net, bf16.data, bf16.prep, bf16.infer);
  const auto results = push_moving_frames({&exact, &fast}, config.data.clip_length + 3, config.model.input_size);
  const double worst = worst_score_gap(results[0], results[1]);
  EXPECT_LT(worst, 0.05) << "bf16 heads drift from fp32";
}

// infer.heads_precision int8 (the heads' large products in int8): scores near the fp32 ones on
// every frame, from an estimator that shares its net with an fp32 one (the precision is set per
// heads pass, not left on the net).
TEST(StreamingEstimator, Int8HeadsScoreCloseToFp32OnASharedNet) {
  ExperimentConfig config = test::tiny_config();
  torch::manual_seed(3);
  model::ImportanceNet net(config.model);
  ExperimentConfig int8 = config;
  int8.infer.heads_precision = "int8";
  StreamingEstimator exact(net, config.data, config.prep, config.infer);
  StreamingEstimator fast(net, int8.data, int8.prep, int8.infer);
  StreamingEstimator again(net, config.data, config.prep, config.infer);
  const auto results = push_moving_frames({&exact, &fast, &again}, config.data.clip_length + 3, config.model.input_size);
  EXPECT_EQ(worst_score_gap(results[0], results[2]), 0.0) << "fp32 estimators agree exactly";
  const double worst = worst_score_gap(results[0], results[1]);
  EXPECT_LT(worst, 0.05) << "int8 heads drift from fp32";
  EXPECT_GT(worst, 0.0) << "int8 heads ran";
}

// `important` follows the threshold set (eval.threshold through make_estimator), not 0.5.
TEST(StreamingEstimator, ImportantFollowsTheThreshold) {
  ExperimentConfig config = test::tiny_config();
  config.infer.reasons = false;
  torch::manual_seed(3);
  model::ImportanceNet net(config.model);
  StreamingEstimator all(net, config.data, config.prep, config.infer), none(net, config.data, config.prep, config.infer),
      half(net, config.data, config.prep, config.infer);
  all.set_threshold(0.0);
  none.set_threshold(1.01);
  for (int f = 0; f < 3; ++f) {
    StreamFrame in;
    in.objects = {{1, {10.f + f, 10, 40.f + f, 30}, -1}, {2, {60, 20, 90, 50}, -1}};
    in.rgb = test::drive_frame(f, in.objects);
    in.semantic = semantic_image(f, in.objects, config.model.input_size);
    const auto a = all.push(in), b = none.push(in), c = half.push(in);
    ASSERT_EQ(a.objects.size(), 2u);
    for (size_t k = 0; k < a.objects.size(); ++k) {
      EXPECT_TRUE(a.objects[k].important);
      EXPECT_FALSE(b.objects[k].important);
      EXPECT_EQ(c.objects[k].important, c.objects[k].score >= 0.5f);
      EXPECT_EQ(a.objects[k].score, b.objects[k].score);
    }
  }
}

// infer.reasons with the paper's network: each important object's log-odds drop with each
// guidance factor off (computed on the important objects alone) and its reason, the factor of the
// largest drop (bottom_up when none lowers its score); the scores untouched by the passes.
TEST(StreamingEstimator, GivesAGuidanceReasonWithEveryImportantObject) {
  ExperimentConfig config = test::tiny_config();
  torch::manual_seed(5);
  model::ImportanceNet net(config.model);
  ExperimentConfig silent = config;
  silent.infer.reasons = false;
  StreamingEstimator explained(net, config.data, config.prep, config.infer);
  StreamingEstimator plain(net, silent.data, silent.prep, silent.infer);
  int objects = 0, explained_frames = 0;
  for (int f = 0; f < 12; ++f) {
    StreamFrame in;
    in.objects = {{1, {10.f + f, 10, 40.f + f, 30}, -1}, {2, {60, 20, 90, 50}, -1}, {3, {5, 40, 30, 60.f - f}, -1}};
    in.rgb = test::drive_frame(f, in.objects);
    in.semantic = semantic_image(f, in.objects, config.model.input_size);
    in.yaw_rate_deg_s = f % 2 ? 6.0 : -6.0;
    const auto a = explained.push(in), b = plain.push(in);
    EXPECT_TRUE(b.reason_names.empty());
    ASSERT_EQ(a.objects.size(), b.objects.size());
    const bool any = std::any_of(a.objects.begin(), a.objects.end(), [](const ObjectScore& o) { return o.important; });
    if (!any) {
      EXPECT_TRUE(a.reason_names.empty());
      continue;
    }
    ++explained_frames;
    EXPECT_EQ(a.reason_names, (std::vector<std::string>{"intention", "semantic", "traffic_rule"}));
    for (size_t k = 0; k < a.objects.size(); ++k) {
      const ObjectScore& o = a.objects[k];
      EXPECT_EQ(o.score, b.objects[k].score);
      EXPECT_TRUE(b.objects[k].reason.empty() && b.objects[k].contributions.empty());
      if (!o.important) {
        EXPECT_TRUE(o.reason.empty() && o.contributions.empty());
        continue;
      }
      ++objects;
      ASSERT_EQ(o.contributions.size(), 3u);
      const auto top = std::max_element(o.contributions.begin(), o.contributions.end());
      const std::string expected = *top > 0 ? a.reason_names[static_cast<size_t>(top - o.contributions.begin())] : "bottom_up";
      EXPECT_EQ(o.reason, expected) << "frame " << f << " object " << o.track_id;
    }
  }
  EXPECT_GT(explained_frames, 0) << "no frame of this seed had an important object";
  EXPECT_GE(objects, explained_frames);
}

TEST(StreamingEstimator, BadFramesAreErrors) {
  ExperimentConfig config = test::tiny_config();
  model::ImportanceNet net(config.model);
  StreamingEstimator stream(net, config.data, config.prep, config.infer);
  StreamFrame in;
  in.objects = {{1, {10, 10, 40, 30}, -1}, {1, {60, 20, 90, 50}, -1}};
  in.rgb = test::drive_frame(0, in.objects);
  in.semantic = semantic_image(0, in.objects, config.model.input_size);
  EXPECT_THROW(stream.push(in), Error);  // track id 1 twice
  in.objects.pop_back();
  in.semantic = cv::Mat();
  EXPECT_THROW(stream.push(in), Error);  // the model needs G
  in.semantic = semantic_image(0, in.objects, config.model.input_size);
  EXPECT_NO_THROW(stream.push(in));
  StreamFrame bigger = in;
  cv::resize(in.rgb, bigger.rgb, cv::Size(test::kWidth * 2, test::kHeight));
  EXPECT_THROW(stream.push(bigger), Error);  // frames of a stream have one size
  StreamFrame grey = in;
  cv::cvtColor(in.rgb, grey.rgb, cv::COLOR_RGB2GRAY);
  EXPECT_THROW(stream.push(grey), Error);
  EXPECT_EQ(stream.frames_pushed(), 1);
}

TEST(StreamingEstimator, InputSizesMustAgree) {
  ExperimentConfig config = test::tiny_config();
  model::ImportanceNet net(config.model);
  config.prep.input_size = 96;
  EXPECT_THROW(StreamingEstimator(net, config.data, config.prep, config.infer), Error);
}

}  // namespace
}  // namespace toi::infer
