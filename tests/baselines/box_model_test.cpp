// The factory and the errors every kind shares: unknown kinds and values, states of another
// kind, tables of other columns, tables it cannot learn from.
#include "baselines/box_model.h"

#include <gtest/gtest.h>

#include "core/error.h"
#include "toy_data.h"

namespace toi::baselines {
namespace {

// The toi::Error message of f(), or "" when it does not throw one.
template <class F>
std::string error_of(F f) {
  try {
    f();
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

#define EXPECT_ERROR_HAS(statement, text)                                               \
  do {                                                                                  \
    const std::string message = error_of([&] { statement; });                           \
    EXPECT_NE(message.find(text), std::string::npos) << "message: '" << message << "'"; \
  } while (0)

BaselineConfig fast_config() {
  BaselineConfig c;
  c.mlp_epochs = 5;
  c.xgb_trees = 5;
  c.ohnbar_window = 1;
  return c;
}

FeatureTable train_table_for(const BoxModel& m, const BaselineConfig& config) {
  if (m.feature_set() == "box") return test::threshold_table(40, 21);
  FeatureTable t = test::empty_table("ohnbar", config);
  for (int i = 0; i < 40; ++i) test::add_row(t, {{"height@0", 0.01f * i}}, i >= 20 ? 1 : 0);
  return t;
}

TEST(BoxModelFactory, MakesEveryKind) {
  EXPECT_EQ(box_model_kinds(),
            (std::vector<std::string>{"heuristic", "logreg", "mlp", "xgboost", "ohnbar"}));
  for (const auto& kind : box_model_kinds()) {
    auto m = make_box_model(kind, fast_config());
    ASSERT_TRUE(m) << kind;
    EXPECT_EQ(m->kind(), kind);
    EXPECT_EQ(m->needs_fit(), kind != "heuristic");
    EXPECT_EQ(m->feature_set(), kind == "ohnbar" ? "ohnbar" : "box");
  }
}

TEST(BoxModelFactory, EveryKindFitsScoresAndRoundTrips) {
  const BaselineConfig config = fast_config();
  for (const auto& kind : box_model_kinds()) {
    auto m = make_box_model(kind, config);
    const FeatureTable t = train_table_for(*m, config);
    m->fit(t);
    const auto s = m->score(t);
    ASSERT_EQ(s.size(), static_cast<size_t>(t.rows())) << kind;
    for (double v : s) EXPECT_TRUE(v >= 0 && v <= 1) << kind << " " << v;
    const nlohmann::json state = nlohmann::json::parse(m->save().dump());
    EXPECT_EQ(state.at("kind"), kind);
    EXPECT_EQ(state.at("feature_names").size(), static_cast<size_t>(t.cols())) << kind;
    auto loaded = make_box_model(kind, config);
    loaded->load(state);
    EXPECT_EQ(loaded->score(t), s) << kind;
  }
}

TEST(BoxModelErrors, UnknownKind) {
  EXPECT_ERROR_HAS(make_box_model("svm", BaselineConfig{}),
                   "unknown box model kind 'svm' (expected one of heuristic, logreg, mlp, "
                   "xgboost, ohnbar)");
}

TEST(BoxModelErrors, UnknownHeuristic) {
  BaselineConfig c;
  c.heuristic = "size";
  EXPECT_ERROR_HAS(make_box_model("heuristic", c), "baselines.heuristic = 'size'");
  EXPECT_ERROR_HAS(make_box_model("heuristic", c), "area_centrality");
}

TEST(BoxModelErrors, ConfigOutOfRange) {
  BaselineConfig c;
  c.mlp_epochs = 0;
  EXPECT_ERROR_HAS(make_box_model("mlp", c), "baselines.mlp_epochs = 0 (expected >= 1)");
  c = BaselineConfig{};
  c.xgb_subsample = 1.5;
  EXPECT_ERROR_HAS(make_box_model("xgboost", c), "xgb_subsample");
}

TEST(BoxModelErrors, LoadOfAnotherKindsState) {
  const BaselineConfig config = fast_config();
  auto logreg = make_box_model("logreg", config);
  logreg->fit(test::threshold_table(40, 22));
  const nlohmann::json state = logreg->save();
  for (const std::string kind : {"heuristic", "mlp", "xgboost", "ohnbar"})
    EXPECT_ERROR_HAS(make_box_model(kind, config)->load(state),
                     "state of kind 'logreg' (expected '" + kind + "')");
  EXPECT_ERROR_HAS(make_box_model("logreg", config)->load(nlohmann::json::array()),
                   "state is not a JSON object");
  nlohmann::json renamed = state;
  renamed["feature_names"][3] = "height";
  EXPECT_ERROR_HAS(make_box_model("logreg", config)->load(renamed),
                   "column 3 is 'height' (expected 'h')");
  nlohmann::json broken = state;
  broken.erase("weights");
  EXPECT_ERROR_HAS(make_box_model("logreg", config)->load(broken), "malformed state");
}

TEST(BoxModelErrors, ScoreWithTheWrongColumns) {
  const BaselineConfig config = fast_config();
  FeatureTable narrow;
  narrow.names = {"a", "b", "c", "d", "e"};
  narrow.x.assign(10, 0.f);
  narrow.labels = {0, 1};
  for (const auto& kind : box_model_kinds()) {
    auto m = make_box_model(kind, config);
    m->fit(train_table_for(*m, config));
    const std::string expected = "table has 5 columns (expected " +
                                 std::to_string(feature_names(m->feature_set(), config).size());
    EXPECT_ERROR_HAS(m->score(narrow), expected);
    EXPECT_ERROR_HAS(m->fit(narrow), expected);
  }
}

TEST(BoxModelErrors, ScoreBeforeFit) {
  for (const std::string kind : {"logreg", "mlp", "xgboost", "ohnbar"})
    EXPECT_ERROR_HAS(make_box_model(kind, fast_config())->score(test::empty_table()),
                     "score before fit");
}

TEST(BoxModelErrors, TablesItCannotLearnFrom) {
  FeatureTable single = test::empty_table();
  for (int i = 0; i < 5; ++i) test::add_row(single, {{"cx", 0.1f * i}}, 0);
  for (const std::string kind : {"logreg", "mlp", "xgboost"}) {
    auto m = make_box_model(kind, fast_config());
    EXPECT_ERROR_HAS(m->fit(test::empty_table()), "empty training table");
    EXPECT_ERROR_HAS(m->fit(single), "only label 0 in its 5 rows (expected both classes)");
  }
}

}  // namespace
}  // namespace toi::baselines
