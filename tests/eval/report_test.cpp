// Per-drive evaluation, the scores CSV round trip, and the report and table texts.
#include "eval/report.h"

#include <gtest/gtest.h>

#include <cmath>

#include "core/error.h"
#include "eval/paper_tables.h"

namespace toi::eval {
namespace {

std::vector<ScoredObject> example() {
  return {{"0001", 10, 1, 1, 0.9}, {"0001", 10, 2, 0, 0.8}, {"0001", 11, 1, 1, 0.7},
          {"0001", 11, 2, 0, 0.1}, {"0009", 5, 3, 0, 0.6},  {"0009", 6, 3, 0, 0.2}};
}

TEST(Evaluate, PerDriveAndPooled) {
  const auto e = evaluate(example(), 0.5);
  ASSERT_EQ(e.per_drive.size(), 2u);
  EXPECT_EQ(e.per_drive[0].first, "0001");
  EXPECT_NEAR(e.per_drive[0].second.ap, (1.0 + 2.0 / 3.0) / 2.0, 1e-12);
  EXPECT_EQ(e.per_drive[1].first, "0009");
  EXPECT_TRUE(std::isnan(e.per_drive[1].second.ap));  // no important object in 0009
  EXPECT_DOUBLE_EQ(e.per_drive[1].second.accuracy, 0.5);
  // Pooled ranking: 0.9+ 0.8- 0.7+ 0.6- 0.2- 0.1-: AP = 1/2 * 1 + 1/2 * 2/3.
  EXPECT_EQ(e.overall.objects, 6);
  EXPECT_NEAR(e.overall.ap, (1.0 + 2.0 / 3.0) / 2.0, 1e-12);
  // At 0.5: TP 2, FP 2, TN 2: F1 = 4 / 6, Acc = 4 / 6.
  EXPECT_NEAR(e.overall.f1, 2.0 / 3.0, 1e-12);
  EXPECT_NEAR(e.overall.accuracy, 2.0 / 3.0, 1e-12);
}

TEST(ScoresCsv, RoundTrip) {
  const auto objects = example();
  const auto back = parse_scores_csv(scores_csv(objects), "scores.csv");
  ASSERT_EQ(back.size(), objects.size());
  for (size_t i = 0; i < objects.size(); ++i) {
    EXPECT_EQ(back[i].drive_id, objects[i].drive_id);
    EXPECT_EQ(back[i].frame, objects[i].frame);
    EXPECT_EQ(back[i].obj_id, objects[i].obj_id);
    EXPECT_EQ(back[i].label, objects[i].label);
    EXPECT_DOUBLE_EQ(back[i].score, objects[i].score);
  }
}

TEST(ScoresCsv, MalformedRowsNameTheLine) {
  const std::string header = "drive,frame,obj_id,label,score\n";
  try {
    parse_scores_csv(header + "0001,1,2,1,0.5\n0001,1,3,2,0.5\n", "s.csv");
    FAIL() << "label 2 accepted";
  } catch (const Error& e) {
    EXPECT_EQ(e.line(), 3);
  }
  EXPECT_THROW(parse_scores_csv(header + "0001,1,2,1\n", "s.csv"), Error);
  EXPECT_THROW(parse_scores_csv(header + "0001,x,2,1,0.5\n", "s.csv"), Error);
  EXPECT_THROW(parse_scores_csv("frame,score\n", "s.csv"), Error);
}

TEST(Report, NamesPaperFiguresAndOurs) {
  ReportInfo info;
  info.run = "runs/x";
  info.dataset = "toi";
  info.split = "test";
  info.split_kind = "drives";
  info.drives = {"0001", "0009"};
  const auto md = markdown_report(evaluate(example(), 0.5), info);
  EXPECT_NE(md.find("| this run"), std::string::npos);
  EXPECT_NE(md.find("83.3"), std::string::npos);  // our AP (1 + 2/3) / 2
  EXPECT_NE(md.find("AP 60 / F1 54 / Acc 92"), std::string::npos);
  EXPECT_NE(md.find("n/a"), std::string::npos);  // drive 0009 has no positive
  info.dataset = "ohnbar";
  EXPECT_NE(markdown_report(evaluate(example(), 0.5), info).find("AP 64 / F1 53 / Acc 69"),
            std::string::npos);
}

TEST(PaperTables, RowsAsInThePaper) {
  EXPECT_EQ(paper_ablation_table(3).rows.size(), 4u);
  EXPECT_EQ(paper_ablation_table(3).rows[0].ap, 20);
  EXPECT_EQ(paper_ablation_table(5).rows[1].ap, 46);
  EXPECT_EQ(paper_ablation_table(6).rows[1].f1, 15);
  EXPECT_EQ(paper_ablation_table(7).rows.size(), 7u);
  EXPECT_THROW(paper_ablation_table(2), Error);
  EXPECT_EQ(paper_ours().toi_ap, 60);
  EXPECT_EQ(paper_ours().ohnbar_acc, 69);
}

TEST(PaperTables, FormatsOursBesidePaper) {
  const auto& t = paper_ablation_table(5);
  Metrics m = compute_metrics({0.9, 0.8, 0.7, 0.1}, {1, 0, 1, 0}, 0.5);
  const auto text = format_ablation_table(t, {m, std::nullopt, m});
  EXPECT_NE(text.find("Interac."), std::string::npos);
  EXPECT_NE(text.find("83.3"), std::string::npos);
  EXPECT_NE(text.find("| #2 "), std::string::npos);
  EXPECT_THROW(format_ablation_table(t, {m}), Error);
}

}  // namespace
}  // namespace toi::eval
