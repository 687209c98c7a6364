// The "box" and "ohnbar" feature sets on hand-made clips, against hand-computed values.
#include "baselines/features.h"

#include <gtest/gtest.h>

#include <cmath>

#include "core/error.h"
#include "toy_data.h"

namespace toi::baselines {
namespace {

using data::Box;
using test::track;

constexpr float kTol = 1e-6f;
const FrameSize kSize{100, 50};  // 1 px = 0.01 in x, 0.02 in y

// T = 4, frame 100 x 50 px, yaw rate 4.4 deg/s. Objects:
//   1: observed at t = 0, 1, 3 (t = 2 holds t = 1's box), label 1
//   2: observed at t = 3 only
//   3: the same box observed at every frame
data::Clip box_clip() {
  data::Clip c;
  c.drive_id = "0001";
  c.end_frame = 3;
  c.frames = {0, 1, 2, 3};
  c.yaw_rate_deg_s = 4.4;
  c.objects = {track(1, {{10, 10, 30, 30}, {12, 10, 32, 30}, {12, 10, 32, 30}, {20, 5, 40, 35}},
                     {true, true, false, true}, 1),
               track(2, {{45, 20, 55, 45}, {45, 20, 55, 45}, {45, 20, 55, 45}, {45, 20, 55, 45}},
                     {false, false, false, true}),
               track(3, {{70, 30, 90, 40}, {70, 30, 90, 40}, {70, 30, 90, 40}, {70, 30, 90, 40}},
                     {true, true, true, true})};
  return c;
}

// The row of object i as name -> value.
std::map<std::string, float> row_of(const FeatureTable& t, int64_t i) {
  std::map<std::string, float> m;
  for (int64_t j = 0; j < t.cols(); ++j) m[t.names[j]] = t.row(i)[j];
  return m;
}

FeatureTable box_table(const data::Clip& clip, int motion_window) {
  BaselineConfig config;
  config.motion_window = motion_window;
  FeatureTable t;
  append_clip_features(clip, kSize, "box", config, t);
  return t;
}

TEST(BoxFeatures, NamesInOrder) {
  const auto names = feature_names("box", BaselineConfig{});
  // clang-format off
  const std::vector<std::string> expected = {
      "cx", "cy", "w", "h", "area", "center_offset", "bottom", "aspect",
      "dcx", "dh", "dbottom", "has_past",
      "dcx_clip", "dh_clip", "dbottom_clip", "has_past_clip",
      "age",
      "log_objects", "rank_height", "rank_bottom", "rank_center", "is_tallest",
      "rank_area", "is_largest", "height_rel", "area_rel", "nearest",
      "ego_yaw"};
  // clang-format on
  EXPECT_EQ(names, expected);
}

TEST(BoxFeatures, GeometryNow) {
  const FeatureTable t = box_table(box_clip(), 5);
  ASSERT_EQ(t.rows(), 3);
  EXPECT_EQ(t.labels, (std::vector<int>{1, 0, 0}));
  auto r = row_of(t, 0);  // box (20, 5, 40, 35) px
  EXPECT_NEAR(r["cx"], 0.30f, kTol);
  EXPECT_NEAR(r["cy"], 0.40f, kTol);
  EXPECT_NEAR(r["w"], 0.20f, kTol);
  EXPECT_NEAR(r["h"], 0.60f, kTol);
  EXPECT_NEAR(r["area"], 0.12f, kTol);
  EXPECT_NEAR(r["center_offset"], 0.20f, kTol);
  EXPECT_NEAR(r["bottom"], 0.70f, kTol);
  EXPECT_NEAR(r["aspect"], 20.f / 30.f, kTol);  // pixels
  r = row_of(t, 1);                             // box (45, 20, 55, 45)
  EXPECT_NEAR(r["cx"], 0.50f, kTol);
  EXPECT_NEAR(r["center_offset"], 0.f, kTol);
  EXPECT_NEAR(r["bottom"], 0.90f, kTol);
  EXPECT_NEAR(r["aspect"], 0.4f, kTol);
}

TEST(BoxFeatures, MotionAgainstTheEarliestObservedBoxOfTheWindow) {
  // Window 2: t in [1, 2]; t = 2 is held, so the past box is t = 1's (12, 10, 32, 30).
  auto r = row_of(box_table(box_clip(), 2), 0);
  EXPECT_NEAR(r["dcx"], 0.30f - 0.22f, kTol);
  EXPECT_NEAR(r["dh"], 0.60f - 0.40f, kTol);
  EXPECT_NEAR(r["dbottom"], 0.70f - 0.60f, kTol);
  EXPECT_EQ(r["has_past"], 1.f);
  // Window 1: t in [2, 2], only a held box: no past, zeros.
  r = row_of(box_table(box_clip(), 1), 0);
  EXPECT_EQ(r["has_past"], 0.f);
  EXPECT_EQ(r["dcx"], 0.f);
  EXPECT_EQ(r["dh"], 0.f);
  EXPECT_EQ(r["dbottom"], 0.f);
  // The whole clip: t = 0's (10, 10, 30, 30), whatever the window.
  EXPECT_NEAR(r["dcx_clip"], 0.30f - 0.20f, kTol);
  EXPECT_NEAR(r["dh_clip"], 0.60f - 0.40f, kTol);
  EXPECT_NEAR(r["dbottom_clip"], 0.70f - 0.60f, kTol);
  EXPECT_EQ(r["has_past_clip"], 1.f);
}

TEST(BoxFeatures, MotionWithoutPastAndOfAStillTrack) {
  const FeatureTable t = box_table(box_clip(), 5);
  auto r = row_of(t, 1);  // observed now only
  EXPECT_EQ(r["has_past"], 0.f);
  EXPECT_EQ(r["has_past_clip"], 0.f);
  EXPECT_EQ(r["dcx_clip"], 0.f);
  r = row_of(t, 2);  // observed everywhere, never moves
  EXPECT_EQ(r["has_past"], 1.f);
  EXPECT_EQ(r["has_past_clip"], 1.f);
  EXPECT_EQ(r["dh"], 0.f);
  EXPECT_EQ(r["dbottom_clip"], 0.f);
}

TEST(BoxFeatures, AgeContextAndEgo) {
  const FeatureTable t = box_table(box_clip(), 5);
  // heights 0.6, 0.5, 0.2; bottoms 0.7, 0.9, 0.8; |cx - 0.5| 0.2, 0, 0.3.
  const std::vector<float> age = {0.75f, 0.25f, 1.f}, rank_height = {0, 0.5f, 1},
                           rank_bottom = {1, 0, 0.5f}, rank_center = {0.5f, 0, 1},
                           tallest = {1, 0, 0};
  for (int i = 0; i < 3; ++i) {
    auto r = row_of(t, i);
    EXPECT_NEAR(r["age"], age[i], kTol) << i;
    EXPECT_NEAR(r["log_objects"], std::log(4.f), kTol);
    EXPECT_NEAR(r["rank_height"], rank_height[i], kTol) << i;
    EXPECT_NEAR(r["rank_bottom"], rank_bottom[i], kTol) << i;
    EXPECT_NEAR(r["rank_center"], rank_center[i], kTol) << i;
    EXPECT_EQ(r["is_tallest"], tallest[i]) << i;
    EXPECT_NEAR(r["ego_yaw"], 2.f, kTol);  // 4.4 / 2.2
  }
  // areas 0.12, 0.05, 0.04; centres (0.3, 0.4), (0.5, 0.65), (0.8, 0.7).
  const std::vector<float> rank_area = {0, 0.5f, 1}, largest = {1, 0, 0},
                           height_rel = {1, 0.5f / 0.6f, 0.2f / 0.6f},
                           area_rel = {1, 0.05f / 0.12f, 0.04f / 0.12f},
                           nearest = {std::hypot(0.2f, 0.25f), std::hypot(0.3f, 0.05f),
                                      std::hypot(0.3f, 0.05f)};
  for (int i = 0; i < 3; ++i) {
    auto r = row_of(t, i);
    EXPECT_NEAR(r["rank_area"], rank_area[i], kTol) << i;
    EXPECT_EQ(r["is_largest"], largest[i]) << i;
    EXPECT_NEAR(r["height_rel"], height_rel[i], kTol) << i;
    EXPECT_NEAR(r["area_rel"], area_rel[i], kTol) << i;
    EXPECT_NEAR(r["nearest"], nearest[i], kTol) << i;
  }
}

TEST(BoxFeatures, SingleObjectRanksAreZeroAndEgoIsClipped) {
  data::Clip c = box_clip();
  c.objects.resize(1);
  c.yaw_rate_deg_s = -100;
  auto r = row_of(box_table(c, 5), 0);
  EXPECT_EQ(r["rank_height"], 0.f);
  EXPECT_EQ(r["rank_bottom"], 0.f);
  EXPECT_EQ(r["is_tallest"], 1.f);
  EXPECT_EQ(r["nearest"], 1.f);
  EXPECT_EQ(r["area_rel"], 1.f);
  EXPECT_NEAR(r["log_objects"], std::log(2.f), kTol);
  EXPECT_EQ(r["ego_yaw"], -5.f);
}

TEST(BoxFeatures, CueFeaturesAreThreeMoreColumnsAtTheEnd) {
  BaselineConfig config;
  config.cue_features = true;
  const auto names = feature_names("box", config);
  ASSERT_EQ(names.size(), 31u);
  EXPECT_EQ(std::vector<std::string>(names.begin(), names.begin() + 28), feature_names("box", BaselineConfig{}));
  EXPECT_EQ(std::vector<std::string>(names.begin() + 28, names.end()),
            (std::vector<std::string>{"path_ground", "toward_path", "turn_side"}));
  EXPECT_FALSE(box_set_of_width(28).cue_features);
  EXPECT_TRUE(box_set_of_width(31).cue_features);
  EXPECT_THROW(box_set_of_width(30), Error);
}

TEST(BoxFeatures, CueFeaturesOnTheGround) {
  BaselineConfig config;
  config.cue_features = true;
  config.motion_window = 2;
  FeatureTable t;
  append_clip_features(box_clip(), kSize, "box", config, t);
  // Object 1 now: cx 0.3, bottom 0.7 -> 0.2 / 0.25; its window's earliest box (t = 1): cx 0.22,
  // bottom 0.6 -> 0.28 / 0.15. Object 2: on the centre line, no past. Object 3: cx 0.8, bottom
  // 0.8, still. ego_yaw 2 (4.4 deg/s, a left turn): turn_side = 2 * 2 (cx - 0.5).
  const std::vector<float> ground = {0.8f, 0.f, 0.3f / 0.35f}, toward = {0.28f / 0.15f - 0.8f, 0.f, 0.f},
                           side = {-0.8f, 0.f, 1.2f};
  for (int i = 0; i < 3; ++i) {
    auto r = row_of(t, i);
    EXPECT_NEAR(r["path_ground"], ground[i], 1e-5f) << i;
    EXPECT_NEAR(r["toward_path"], toward[i], 1e-5f) << i;
    EXPECT_NEAR(r["turn_side"], side[i], 1e-5f) << i;
  }
  // A foot above the horizon: the depth floors at 0.02 and the offset caps at 10.
  data::Clip far = box_clip();
  far.objects = {track(4, {{85, 5, 95, 15}}, {true})};  // cx 0.9, bottom 0.3
  FeatureTable f;
  append_clip_features(far, kSize, "box", config, f);
  EXPECT_EQ(row_of(f, 0)["path_ground"], 10.f);
}

TEST(FeatureTable, RowsFollowClipsThenObjectsAndUseEachDrivesSize) {
  data::Clip a = box_clip(), b = box_clip();
  b.drive_id = "0002";
  b.objects.resize(2);
  const auto size_of = [](const std::string& id) {
    return id == "0001" ? FrameSize{100, 50} : FrameSize{200, 100};
  };
  const FeatureTable t = feature_table({&a, &b}, size_of, "box", BaselineConfig{});
  ASSERT_EQ(t.rows(), 5);
  EXPECT_EQ(t.cols(), 28);
  EXPECT_EQ(t.x.size(), 5u * 28u);
  EXPECT_NEAR(row_of(t, 0)["cx"], 0.30f, kTol);
  EXPECT_NEAR(row_of(t, 3)["cx"], 0.15f, kTol);  // drive 0002: 200 px wide
  EXPECT_EQ(t.labels, (std::vector<int>{1, 0, 0, 1, 0}));
  // No clip: the names are still there.
  EXPECT_EQ(feature_table({}, nullptr, "box", BaselineConfig{}).cols(), 28);
}

TEST(FeatureTable, RejectsUnknownSetsMixedSetsAndBadObjects) {
  const data::Clip c = box_clip();
  FeatureTable t;
  EXPECT_THROW(append_clip_features(c, kSize, "boxes", BaselineConfig{}, t), Error);
  append_clip_features(c, kSize, "box", BaselineConfig{}, t);
  EXPECT_THROW(append_clip_features(c, kSize, "ohnbar", BaselineConfig{}, t), Error);
  data::Clip bad = c;
  bad.objects[0].observed.pop_back();
  FeatureTable u;
  EXPECT_THROW(append_clip_features(bad, kSize, "box", BaselineConfig{}, u), Error);
  EXPECT_THROW(append_clip_features(c, FrameSize{0, 50}, "box", BaselineConfig{}, u), Error);
  try {
    feature_names("3d", BaselineConfig{});
    FAIL() << "expected toi::Error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("unknown feature set '3d' (expected box or ohnbar)"),
              std::string::npos)
        << e.what();
  }
}

// ---- ohnbar --------------------------------------------------------------------------

TEST(OhnBarFeatures, ColumnCountAndNames) {
  for (int window : {0, 3, 10}) {
    BaselineConfig config;
    config.ohnbar_window = window;
    const auto names = feature_names("ohnbar", config);
    const size_t per_frames = 12u * (1 + window);
    ASSERT_EQ(names.size(), 2 * per_frames) << window;
    EXPECT_EQ(names[0], "height@0");
    EXPECT_EQ(names[11], "has_ego@0");
    EXPECT_EQ(names[per_frames], "dct_0");
    EXPECT_EQ(names.back(), "dct_" + std::to_string(per_frames - 1));
    if (window > 0) {
      EXPECT_EQ(names[12], "height@-1");
    }
  }
  EXPECT_EQ(feature_names("ohnbar", BaselineConfig{}).size(), 264u);  // default window 10
}

TEST(OhnBarFeatures, DctOfAConstantIsItsFirstCoefficient) {
  const std::vector<double> v(24, 0.7);
  const auto d = dct_ii(v);
  ASSERT_EQ(d.size(), 24u);
  EXPECT_NEAR(d[0], 0.7 * std::sqrt(24.0), 1e-12);
  for (size_t k = 1; k < d.size(); ++k) EXPECT_NEAR(d[k], 0.0, 1e-12) << k;
}

TEST(OhnBarFeatures, DctIsOrthonormal) {
  // Parseval: |DCT(v)| = |v|; and DCT of e_0 = s_k cos(pi k / (2L)).
  std::vector<double> v = {1, -2, 0.5, 3, 0, 4};
  double e = 0, ed = 0;
  for (double x : v) e += x * x;
  for (double x : dct_ii(v)) ed += x * x;
  EXPECT_NEAR(ed, e, 1e-12);
  const auto d = dct_ii({1, 0, 0, 0});
  EXPECT_NEAR(d[0], 0.5, 1e-12);
  EXPECT_NEAR(d[1], std::sqrt(0.5) * std::cos(std::acos(-1.0) / 8), 1e-12);
}

// T = 4, frame 100 x 50. A moves +2 px a frame (centre 0.5 now), B below it and overlapping,
// unobserved at t = 1; C touches the left border; D extends beyond it.
data::Clip ohnbar_clip() {
  data::Clip c;
  c.drive_id = "0001";
  c.frames = {0, 1, 2, 3};
  c.objects = {
      track(1, {{34, 20, 54, 40}, {36, 20, 56, 40}, {38, 20, 58, 40}, {40, 20, 60, 40}},
            {true, true, true, true}, 1),
      track(2, {{60, 30, 80, 45}, {50, 25, 70, 45}, {50, 25, 70, 45}, {50, 25, 70, 45}},
            {true, false, true, true}),
      track(3, {{0, 10, 10, 20}, {0, 10, 10, 20}, {0, 10, 10, 20}, {0, 10, 10, 20}},
            {true, true, true, true}),
      track(4, {{-10, 10, 10, 20}, {-10, 10, 10, 20}, {-10, 10, 10, 20}, {-10, 10, 10, 20}},
            {true, true, true, true})};
  return c;
}

FeatureTable ohnbar_table(const data::Clip& clip, int window) {
  BaselineConfig config;
  config.ohnbar_window = window;
  FeatureTable t;
  append_clip_features(clip, kSize, "ohnbar", config, t);
  return t;
}

TEST(OhnBarFeatures, AttributesNow) {
  const FeatureTable t = ohnbar_table(ohnbar_clip(), 2);
  ASSERT_EQ(t.rows(), 4);
  ASSERT_EQ(t.cols(), 2 * 12 * 3);
  auto a = row_of(t, 0);  // (40, 20, 60, 40): cx 0.5, h 0.4, bottom 0.8
  EXPECT_NEAR(a["height@0"], 0.4f, kTol);
  EXPECT_NEAR(a["h_over_w@0"], 1.f, kTol);
  EXPECT_EQ(a["truncation@0"], 0.f);
  // B (50, 25, 70, 45) is lower: it covers 10 x 15 px of A's 20 x 20.
  EXPECT_NEAR(a["occlusion@0"], 150.f / 400.f, kTol);
  EXPECT_NEAR(a["lateral@0"], 0.f, kTol);
  EXPECT_NEAR(a["inv_height@0"], 2.5f, kTol);
  EXPECT_NEAR(a["bottom@0"], 0.8f, kTol);
  EXPECT_NEAR(a["angle@0"], 0.f, kTol);
  EXPECT_NEAR(a["speed_cx@0"], 0.02f, kTol);
  EXPECT_NEAR(a["speed_h@0"], 0.f, kTol);
  EXPECT_EQ(a["ego_yaw@0"], 0.f);
  EXPECT_EQ(a["has_ego@0"], 0.f);    // yaw rate exactly 0: no OXTS
  auto b = row_of(t, 1);             // (50, 25, 70, 45): cx 0.6, h 0.4, bottom 0.9
  EXPECT_EQ(b["occlusion@0"], 0.f);  // A is higher on screen
  EXPECT_NEAR(b["lateral@0"], 0.1f / 0.4f, kTol);
  EXPECT_NEAR(b["angle@0"], std::atan2(0.1f, 0.9f - 0.45f), kTol);
  EXPECT_EQ(row_of(t, 2)["truncation@0"], 1.f);           // touches the border
  EXPECT_NEAR(row_of(t, 3)["truncation@0"], 0.5f, kTol);  // half outside
}

TEST(OhnBarFeatures, EarlierFramesAndStandIns) {
  data::Clip c = ohnbar_clip();
  c.yaw_rate_deg_s = 1.1;
  const FeatureTable t = ohnbar_table(c, 5);
  auto a = row_of(t, 0);
  EXPECT_NEAR(a["speed_cx@-1"], 0.02f, kTol);  // t = 2 against t = 1
  EXPECT_NEAR(a["speed_cx@-3"], 0.f, kTol);    // t = 0: no earlier frame
  EXPECT_EQ(a["ego_yaw@-2"], 0.5f);
  EXPECT_EQ(a["has_ego@0"], 1.f);
  EXPECT_EQ(a["bottom@-4"], a["bottom@0"]);  // before the clip: current values
  EXPECT_EQ(a["speed_cx@-5"], a["speed_cx@0"]);
  auto b = row_of(t, 1);
  // t = 1 unobserved: the current values stand in; t = 0 is B's own (60, 30, 80, 45).
  for (const char* attr : {"height", "bottom", "lateral", "speed_cx"})
    EXPECT_EQ(b[std::string(attr) + "@-2"], b[std::string(attr) + "@0"]) << attr;
  EXPECT_NEAR(b["height@-3"], 0.3f, kTol);
  // At t = 2, B's speed is against t = 0 (t = 1 unobserved): (0.6 - 0.7) / 2.
  EXPECT_NEAR(b["speed_cx@-1"], -0.05f, kTol);
}

TEST(OhnBarFeatures, DctColumnsAreTheDctOfTheAttributes) {
  const FeatureTable t = ohnbar_table(ohnbar_clip(), 2);
  const int64_t L = t.cols() / 2;
  std::vector<double> v(t.row(0), t.row(0) + L);
  const auto d = dct_ii(v);
  for (int64_t k = 0; k < L; ++k) EXPECT_NEAR(t.row(0)[L + k], d[k], 1e-4) << k;
}

}  // namespace
}  // namespace toi::baselines
