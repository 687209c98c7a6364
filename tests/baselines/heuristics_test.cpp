// Heuristics: the corridor's exact area share, and each heuristic's ordering of boxes.
#include "baselines/heuristics.h"

#include <gtest/gtest.h>

#include <cmath>

#include "core/error.h"
#include "toy_data.h"

namespace toi::baselines {
namespace {

using test::add_row;
using test::empty_table;

// The corridor share by a fine midpoint sum over a grid (the slow reference).
double corridor_share_grid(double x1, double y1, double x2, double y2) {
  const int n = 2000;
  int inside = 0;
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) {
      const double x = x1 + (x2 - x1) * (i + 0.5) / n, y = y1 + (y2 - y1) * (j + 0.5) / n;
      const double t = (y - 0.45) / 0.55;  // 0 at the horizon, 1 at the bottom
      if (y >= 0.45 && y <= 1 && x >= 0.47 - 0.22 * t && x <= 0.53 + 0.22 * t) ++inside;
    }
  return static_cast<double>(inside) / (static_cast<double>(n) * n);
}

TEST(Corridor, FullyInsideIsOneFullyOutsideIsZero) {
  EXPECT_DOUBLE_EQ(corridor_share(0.45, 0.80, 0.55, 0.95), 1.0);
  EXPECT_DOUBLE_EQ(corridor_share(0.00, 0.50, 0.10, 0.90), 0.0);  // left of it
  EXPECT_DOUBLE_EQ(corridor_share(0.45, 0.10, 0.55, 0.40), 0.0);  // above the horizon
  EXPECT_DOUBLE_EQ(corridor_share(0.5, 0.5, 0.5, 0.9), 0.0);      // zero area
}

TEST(Corridor, PartialBoxesMatchAFineGrid) {
  const double boxes[][4] = {{0.40, 0.30, 0.60, 0.90},   // crosses the horizon
                             {0.20, 0.60, 0.40, 1.10},   // crosses the left edge and y = 1
                             {0.48, 0.46, 0.90, 0.70},   // the right edge cuts it
                             {0.00, 0.00, 1.00, 1.00}};  // the whole frame
  for (const auto& b : boxes)
    EXPECT_NEAR(corridor_share(b[0], b[1], b[2], b[3]), corridor_share_grid(b[0], b[1], b[2], b[3]),
                2e-3)
        << b[0] << " " << b[1] << " " << b[2] << " " << b[3];
  // The whole frame: trapezoid area (0.06 + 0.5) / 2 * 0.55 exactly.
  EXPECT_NEAR(corridor_share(0, 0, 1, 1), 0.28 * 0.55, 1e-12);
}

// One "box" row of a box given in frame-relative x1 y1 x2 y2.
void add_box(FeatureTable& t, float x1, float y1, float x2, float y2) {
  const float w = x2 - x1, h = y2 - y1, cx = 0.5f * (x1 + x2);
  add_row(t,
          {{"cx", cx},
           {"cy", 0.5f * (y1 + y2)},
           {"w", w},
           {"h", h},
           {"area", w * h},
           {"center_offset", std::abs(cx - 0.5f)},
           {"bottom", y2}},
          0);
}

std::vector<double> scores_of(const std::string& heuristic, const FeatureTable& t) {
  return HeuristicModel(heuristic).score(t);
}

TEST(Heuristics, AreaRanksABiggerBoxHigher) {
  FeatureTable t = empty_table();
  add_box(t, 0.1f, 0.5f, 0.2f, 0.6f);  // 0.01
  add_box(t, 0.1f, 0.5f, 0.4f, 0.9f);  // 0.12
  const auto s = scores_of("area", t);
  EXPECT_GT(s[1], s[0]);
  EXPECT_NEAR(s[0], 0.5, 1e-6);  // r = r_half = 0.01
  for (double v : s) EXPECT_TRUE(v >= 0 && v <= 1);
}

TEST(Heuristics, AreaCentralityPrefersTheCentralOfTwoEqualBoxes) {
  FeatureTable t = empty_table();
  add_box(t, 0.80f, 0.5f, 0.95f, 0.7f);
  add_box(t, 0.42f, 0.5f, 0.57f, 0.7f);
  add_box(t, 0.98f, 0.5f, 1.13f, 0.7f);  // centre beyond 0.75 * 2: clipped at 0
  const auto s = scores_of("area_centrality", t);
  EXPECT_GT(s[1], s[0]);
  EXPECT_EQ(s[2], 0.0);
}

TEST(Heuristics, BottomPrefersTheLowerBox) {
  FeatureTable t = empty_table();
  add_box(t, 0.4f, 0.5f, 0.5f, 0.6f);
  add_box(t, 0.4f, 0.5f, 0.5f, 0.95f);
  const auto s = scores_of("bottom", t);
  EXPECT_GT(s[1], s[0]);
}

TEST(Heuristics, CorridorPrefersACentredBoxNearTheBottom) {
  FeatureTable t = empty_table();
  add_box(t, 0.45f, 0.75f, 0.55f, 0.95f);  // centred, near the bottom: inside
  add_box(t, 0.02f, 0.60f, 0.20f, 0.95f);  // at the left edge of the frame: outside
  add_box(t, 0.02f, 0.60f, 0.10f, 0.80f);  // outside too, smaller
  const auto s = scores_of("corridor", t);
  EXPECT_GT(s[0], s[1]);
  EXPECT_GT(s[0], 0.5);
  EXPECT_GT(s[1], s[2]);  // the tiny area term breaks the tie
  EXPECT_LT(s[1], 0.01);
}

TEST(Heuristics, NeedNoFitAndRoundTrip) {
  HeuristicModel m("corridor");
  EXPECT_FALSE(m.needs_fit());
  EXPECT_EQ(m.feature_set(), "box");
  FeatureTable t = empty_table();
  add_box(t, 0.3f, 0.6f, 0.6f, 0.9f);
  add_box(t, 0.7f, 0.6f, 0.9f, 0.9f);
  HeuristicModel loaded("area");
  loaded.load(nlohmann::json::parse(m.save().dump()));
  EXPECT_EQ(loaded.heuristic(), "corridor");
  EXPECT_EQ(loaded.score(t), m.score(t));
}

TEST(Heuristics, UnknownHeuristicIsAnError) {
  EXPECT_THROW(HeuristicModel("size"), Error);
  auto state = HeuristicModel("area").save();
  state["heuristic"] = "size";
  HeuristicModel m("area");
  EXPECT_THROW(m.load(state), Error);
  EXPECT_EQ(m.heuristic(), "area");
}

}  // namespace
}  // namespace toi::baselines
