// `toi ablate` end to end on a small synthetic set: Table 6 (3 rows) with the tiny config and two
// seeds, then the same command again, which resumes every finished row instead of retraining it,
// then Table 5 into the same folder, which shares the full model's runs instead of retraining it.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "config/experiment.h"
#include "core/error.h"
#include "core/fs.h"
#include "core/text.h"
#include "test_util.h"
#include "train/ablate.h"
#include "train_fixtures.h"

namespace toi::train {
namespace {

TEST(Ablate, SeedsGiveMeansCisPairedDifferencesAndRuleColumnsAndResume) {
  at::set_num_threads(2);
  test::TempDir dir;
  ExperimentConfig config = test::tiny_image_config();
  config.data.test_drives = {"0002"};
  config.train.epochs = 1;
  config.eval.bootstrap = 50;
  config.eval.pr_curve = false;
  const DataSources sources = test::prepared_synth_set(dir.str(), config);
  atomic_write(dir / "base.yaml", to_yaml(config));

  AblateRequest request;
  request.table = 6;
  request.ablation_dir = std::string(TOI_SOURCE_DIR) + "/configs/ablation";
  request.base_config = dir / "base.yaml";
  request.sources = sources;
  request.out_dir = dir / "out";
  request.seeds = 2;
  request.progress = false;
  const AblateResult first = run_ablation(request);
  ASSERT_EQ(first.rows.size(), 3u);
  for (const auto& r : first.rows) EXPECT_EQ(r.seeds.size(), 2u);
  EXPECT_TRUE(file_exists(dir / "out/table6_row2/seed1/checkpoint.pt"));
  EXPECT_NE(first.table.find("AP - #1 [paired 95 % CI]"), std::string::npos) << first.table;
  EXPECT_NE(first.table.find("AP "), std::string::npos);
  const auto stats = nlohmann::json::parse(read_file(dir / "out/table6_seeds.json"));
  ASSERT_EQ(stats.size(), 3u);
  EXPECT_EQ(stats[1]["seeds"].get<int>(), 2);
  EXPECT_TRUE(stats[0]["ap_minus_row1_ci95"][0].is_null());  // row 1 against itself
  EXPECT_TRUE(stats[1].contains("rule_ap"));                  // the synthetic set's rule groups
  EXPECT_NEAR(stats[2]["ap_mean"].get<double>(), first.rows[2].test.ap, 1e-9);
  // The full model (last row) against each other row, per rule group, paired.
  EXPECT_TRUE(stats[0].contains("rule_ap_full_minus_row")) << stats.dump(1);
  EXPECT_FALSE(stats[2].contains("rule_ap_full_minus_row"));
  EXPECT_NE(first.table.find(": #3 - row [paired 95 % CI]"), std::string::npos) << first.table;

  // Again: every row is found finished and only re-scored, with the same figures.
  const AblateResult again = run_ablation(request);
  for (size_t k = 0; k < 3; ++k) EXPECT_NEAR(again.rows[k].test.ap, first.rows[k].test.ap, 1e-9) << k;

  // Table 5 into the same folder: its row 3 is the full model, Table 6 row 3's network, so it
  // is scored from that run (same figures, no second checkpoint); rows 1-2 train.
  request.table = 5;
  const AblateResult table5 = run_ablation(request);
  ASSERT_EQ(table5.rows.size(), 3u);
  for (int s = 0; s < 2; ++s) {
    const std::string seed = "/seed" + std::to_string(s);
    EXPECT_EQ(read_file(dir / ("out/table5_row3" + seed + "/same_as.txt")), dir / ("out/table6_row3" + seed) + "\n");
    EXPECT_FALSE(file_exists(dir / ("out/table5_row3" + seed + "/checkpoint.pt")));
    EXPECT_TRUE(file_exists(dir / ("out/table5_row1" + seed + "/checkpoint.pt")));
  }
  EXPECT_NEAR(table5.rows[2].test.ap, first.rows[2].test.ap, 1e-9);
}

// --rows: only the rows asked for train; the table keeps its layout with the others blank; a row
// the table lacks is a clear error before anything trains.
TEST(Ablate, RowsRunsOnlyTheChosenRows) {
  at::set_num_threads(2);
  test::TempDir dir;
  ExperimentConfig config = test::tiny_image_config();
  config.data.test_drives = {"0002"};
  config.train.epochs = 1;
  config.eval.bootstrap = 20;
  config.eval.pr_curve = false;
  const DataSources sources = test::prepared_synth_set(dir.str(), config);
  atomic_write(dir / "base.yaml", to_yaml(config));
  AblateRequest request;
  request.table = 3;
  request.rows = {2};
  request.ablation_dir = std::string(TOI_SOURCE_DIR) + "/configs/ablation";
  request.base_config = dir / "base.yaml";
  request.sources = sources;
  request.out_dir = dir / "out";
  request.progress = false;
  const AblateResult result = run_ablation(request);
  ASSERT_EQ(result.rows.size(), 1u);
  EXPECT_EQ(result.rows[0].index, 1u);
  EXPECT_TRUE(file_exists(dir / "out/table3_row2/checkpoint.pt"));
  EXPECT_FALSE(file_exists(dir / "out/table3_row1"));
  EXPECT_TRUE(file_exists(dir / "out/table3.md"));
  request.rows = {9};
  try {
    run_ablation(request);
    FAIL() << "row 9 of Table 3 accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("Table 3 has rows 1-4"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace toi::train
