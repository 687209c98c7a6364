// Nested by-drive cross-validation (`toi cv --select`, src/train/cross_validation.h): the folds
// that score a choice never make it.
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <array>
#include <filesystem>
#include <random>
#include <set>

#include "core/error.h"
#include "core/fs.h"
#include "core/text.h"
#include "data/split.h"
#include "test_util.h"
#include "train/cross_validation.h"
#include "train_fixtures.h"

namespace toi::train {
namespace {

// Drives whose labels are coin flips (p = 0.2) independent of the boxes: no model can beat the
// base rate on drives it has not seen.
void write_noise_annotations(const std::string& dir, int drives, int frames, int objects) {
  make_dirs(dir);
  std::mt19937 prng(7);
  std::uniform_real_distribution<double> x(0, 1000), y(120, 300), size(20, 160), coin(0, 1);
  for (int d = 0; d < drives; ++d) {
    char name[16];
    std::snprintf(name, sizeof name, "%04d.txt", d + 1);
    std::string text;
    for (int f = 0; f < frames; ++f)
      for (int o = 1; o <= objects; ++o) {
        const double x1 = x(prng), y1 = y(prng), w = size(prng), h = size(prng) / 2;
        char line[128];
        std::snprintf(line, sizeof line, "%d %d %.1f %.1f %.1f %.1f %d\n", f, o, x1, y1, x1 + w,
                      std::min(374.0, y1 + h), coin(prng) < 0.2 ? 1 : 0);
        text += line;
      }
    atomic_write(dir + "/" + name, text);
  }
}

// Drives where the largest box of each frame is the important one, wherever it is.
void write_largest_annotations(const std::string& dir, int drives, int frames, int objects) {
  make_dirs(dir);
  std::mt19937 prng(11);
  std::uniform_real_distribution<double> x(0, 1000), y(120, 300), size(20, 160);
  for (int d = 0; d < drives; ++d) {
    char name[16];
    std::snprintf(name, sizeof name, "%04d.txt", d + 1);
    std::string text;
    for (int f = 0; f < frames; ++f) {
      std::vector<std::array<double, 4>> boxes;
      int largest = 0;
      for (int o = 0; o < objects; ++o) {
        const double x1 = x(prng), y1 = y(prng), w = size(prng), h = size(prng) / 2;
        boxes.push_back({x1, y1, x1 + w, std::min(374.0, y1 + h)});
        const auto area = [](const std::array<double, 4>& b) { return (b[2] - b[0]) * (b[3] - b[1]); };
        if (area(boxes.back()) > area(boxes[static_cast<size_t>(largest)])) largest = o;
      }
      for (int o = 0; o < objects; ++o) {
        const auto& b = boxes[static_cast<size_t>(o)];
        char line[128];
        std::snprintf(line, sizeof line, "%d %d %.1f %.1f %.1f %.1f %d\n", f, o + 1, b[0], b[1], b[2], b[3],
                      o == largest ? 1 : 0);
        text += line;
      }
    }
    atomic_write(dir + "/" + name, text);
  }
}

ExperimentConfig base_config() {
  ExperimentConfig c;
  c.data.clip_length = 4;
  c.data.split = "drives";
  c.eval.pr_curve = false;
  c.eval.bootstrap = 400;
  c.train.threads = 1;
  return c;
}

CvCandidate candidate(const std::string& label, const std::vector<std::string>& sets) {
  CvCandidate c{label, base_config()};
  for (const auto& s : sets) apply_override(c.config, s);
  return c;
}

// Thirteen box-level candidates of every kind.
std::vector<CvCandidate> many_candidates() {
  std::vector<CvCandidate> out;
  for (const char* h : {"area", "area_centrality", "bottom", "corridor"})
    out.push_back(candidate(std::string("heuristic ") + h, {"model.kind=heuristic", std::string("baseline.heuristic=") + h}));
  for (const char* cval : {"0.01", "1", "100"})
    out.push_back(candidate(std::string("logreg C ") + cval, {"model.kind=logreg", std::string("baseline.logreg_c=") + cval}));
  for (const char* depth : {"2", "4", "6"})
    for (const char* sub : {"0.5", "1"})
      out.push_back(candidate(std::string("xgboost depth ") + depth + " subsample " + sub,
                              {"model.kind=xgboost", "baseline.xgb_trees=40", std::string("baseline.xgb_depth=") + depth,
                               std::string("baseline.xgb_subsample=") + sub}));
  return out;
}

CvRequest request(const std::string& ann, const std::string& out, int folds) {
  CvRequest r;
  r.sources.annotations_dir = ann;
  r.folds = folds;
  r.out_dir = out;
  r.hooks.progress = false;
  return r;
}

TEST(NestedCv, IsAtChanceWithoutSignalWhereThePlainCvOfTheBestCandidateIsOptimistic) {
  test::TempDir tmp;
  write_noise_annotations(tmp / "ann", 12, 10, 5);
  const auto candidates = many_candidates();
  double best_plain = -1;
  for (size_t i = 0; i < candidates.size(); ++i) {
    const CvResult plain = run_cross_validation(candidates[i].config,
                                                request(tmp / "ann", tmp / ("plain" + std::to_string(i)), 4));
    best_plain = std::max(best_plain, plain.pooled.overall.ap);
  }
  CvRequest nested = request(tmp / "ann", tmp / "nested", 4);
  nested.candidates = candidates;
  nested.inner_folds = 3;
  const CvResult r = run_cross_validation(candidates.front().config, nested);
  const auto& p = r.pooled.overall;
  const double chance = static_cast<double>(p.positives) / static_cast<double>(p.objects);
  std::printf("chance %.4f, best plain CV AP %.4f, nested AP %.4f [%.4f, %.4f]\n", chance, best_plain, p.ap,
              r.pooled.ap_ci95.lo, r.pooled.ap_ci95.hi);
  for (const auto& f : r.runs) std::printf("fold %d picks %d\n", f.fold, f.chosen);
  // Measured: chance 0.170, the best of 13 plain CVs 0.213, nested 0.194 [0.164, 0.240].
  EXPECT_GT(best_plain, chance + 0.03);  // picking the best of many on the scoring folds flatters
  EXPECT_GT(best_plain, p.ap);
  EXPECT_LE(r.pooled.ap_ci95.lo, chance);  // the nested figure is at chance
  EXPECT_GE(r.pooled.ap_ci95.hi, chance);
}

TEST(NestedCv, InnerRunsNeverSeeTheOuterTestDrivesAndThePicksAreReported) {
  test::TempDir tmp;
  write_largest_annotations(tmp / "ann", 6, 6, 4);
  // The important object is the largest box, wherever it is: area wins every inner CV.
  std::vector<CvCandidate> candidates{
      candidate("corridor", {"model.kind=heuristic", "baseline.heuristic=corridor"}),
      candidate("area", {"model.kind=heuristic", "baseline.heuristic=area"})};
  CvRequest r = request(tmp / "ann", tmp / "nested", 3);
  r.candidates = candidates;
  const CvResult cv = run_cross_validation(candidates.front().config, r);
  ASSERT_EQ(cv.runs.size(), 3u);
  int inner_runs = 0;
  for (const auto& f : cv.runs) {
    EXPECT_EQ(f.chosen, 1) << "fold " << f.fold;
    ASSERT_EQ(f.inner_ap.size(), 2u);
    EXPECT_GT(f.inner_ap[1], f.inner_ap[0]);
    EXPECT_EQ(load_config(f.run_dir + "/config.yaml").baseline.heuristic, "area");
    const std::string inner = tmp / ("nested/inner/seed0/fold" + std::to_string(f.fold));
    for (const auto& entry : std::filesystem::recursive_directory_iterator(inner)) {
      if (entry.path().filename() != "split.txt") continue;
      ++inner_runs;
      const data::Split split = data::read_split(entry.path().string());
      for (const auto* side : {&split.train, &split.test})
        for (const auto& key : *side)
          EXPECT_EQ(std::count(f.test_drives.begin(), f.test_drives.end(), key.first), 0)
              << entry.path() << " holds outer test drive " << key.first;
    }
  }
  EXPECT_EQ(inner_runs, 3 * 2 * 2);  // 3 outer folds x 2 candidates x 2 inner folds (4 drives left)
  const auto j = nlohmann::json::parse(read_file(tmp / "nested/cv.json"));
  EXPECT_EQ(j["select"]["picks"]["area"], 3);
  EXPECT_EQ(j["select"]["picks"]["corridor"], 0);
  EXPECT_EQ(j["folds"][0]["chosen"], "area");
  EXPECT_NE(read_file(tmp / "nested/cv.md").find("## Selection"), std::string::npos);
  // The candidates do not calibrate: the out-of-fold calibration rows and their diagram.
  ASSERT_EQ(j["calibration_out_of_fold"].size(), 3u);
  EXPECT_EQ(j["calibration_out_of_fold"][2]["method"], "isotonic");
  EXPECT_NE(read_file(tmp / "nested/cv.md").find("## Calibration (out of fold)"), std::string::npos);
  EXPECT_TRUE(file_exists(tmp / "nested/reliability.png"));
  // Resumed: the same figures from the finished runs.
  const CvResult again = run_cross_validation(candidates.front().config, r);
  EXPECT_EQ(again.json, cv.json);
}

TEST(ParseCandidate, ReadsTheFileThenTheSharedThenItsOwnOverrides) {
  test::TempDir tmp;
  atomic_write(tmp / "x.yaml", "model:\n  kind: xgboost\nbaseline:\n  xgb_depth: 3\n");
  const CvCandidate c = parse_candidate(tmp / "x.yaml:baseline.xgb_depth=6,baseline.xgb_eta=0.1",
                                        {"baseline.xgb_depth=4", "baseline.xgb_trees=7"});
  EXPECT_EQ(c.config.model.kind, "xgboost");
  EXPECT_EQ(c.config.baseline.xgb_depth, 6);
  EXPECT_EQ(c.config.baseline.xgb_trees, 7);
  EXPECT_DOUBLE_EQ(c.config.baseline.xgb_eta, 0.1);
  EXPECT_EQ(c.label, tmp / "x.yaml:baseline.xgb_depth=6,baseline.xgb_eta=0.1");
  EXPECT_THROW(parse_candidate(tmp / "x.yaml:nope.key=1", {}), Error);
  EXPECT_THROW(parse_candidate(tmp / "missing.yaml", {}), Error);
  EXPECT_THROW(parse_candidate(":a=b", {}), Error);
}

}  // namespace
}  // namespace toi::train
