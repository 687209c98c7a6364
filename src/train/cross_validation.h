#pragma once
// `toi cv`: by-drive K-fold cross-validation with S training seeds (DESIGN.md "Evaluation
// protocol"). Every drive is tested exactly once per seed; the folds are the same for every seed
// (so two configs run with the same data.split_seed are paired fold by fold).
//
//   OUT/folds.txt            `fold drive positives objects` a line (the fold assignment)
//   OUT/seed<S>/fold<K>/     an ordinary run folder (data.split=drives, data.test_drives = the
//                            fold's drives, train.seed = the base seed + S); resumed when it holds
//                            a checkpoint; RUN/eval/ holds its test scores
//   OUT/cv.md, OUT/cv.json   per fold and seed AP / F1 / Acc; pooled over every test object of
//                            every seed; mean and std of the fold APs; the drive-bootstrap 95 % CI
//                            of the pooled AP (eval.bootstrap resamples)
//
// Nested (request.candidates, `toi cv --select`): in each outer fold the model is chosen among
// the candidates by an inner by-drive CV over the outer fold's training drives only (inner folds
// made the same way from those drives; each candidate's inner AP pooled over its inner test
// objects; the highest wins, ties to the earlier candidate), then the winner is trained on the
// whole outer training set and scored on the outer test drives. The outer figures are then
// those of the selection procedure, not of any one candidate: the folds that score a choice
// never make it.
//   OUT/inner/seed<S>/fold<K>/c<I>/fold<J>/  candidate I's inner run (data.drives = the outer
//                                            fold's training drives; eval.calibration none:
//                                            a calibration keeps the AP that chooses); resumed
//                                            like the rest
//   OUT/seed<S>/fold<K>/                     the chosen candidate's outer run
// cv.md / cv.json add which candidate each outer fold picked and every inner AP, and, when the
// candidates are not calibrated themselves (eval.calibration none), the ECE before and after a
// calibration fitted on each outer fold's inner out-of-fold scores (cv_calibration.h), with
// OUT/reliability.png.
//
// Folds are balanced by important-object count: the drives, shuffled by data.split_seed and then
// sorted by important objects (descending, stable), go one by one to the fold with the fewest
// important objects so far (ties: fewest objects, then the lowest fold index).
#include <optional>
#include <string>
#include <vector>

#include "config/experiment.h"
#include "eval/report.h"
#include "train/cv_calibration.h"
#include "train/run_data.h"
#include "train/trainer.h"

namespace toi::train {

// A candidate of a nested cross-validation: a resolved config and how the report names it.
struct CvCandidate {
  std::string label;  // e.g. "configs/baselines/xgboost.yaml:baseline.xgb_depth=6"
  ExperimentConfig config;
};

struct CvRequest {
  DataSources sources;
  int folds = 7;
  int seeds = 1;
  std::string out_dir;
  std::string config_label;  // how the config is named in the outputs (e.g. its file)
  std::string paired_with;   // another `toi cv` output over the same drives (or empty): the
                             // paired drive-bootstrap CI of AP(this) - AP(that) is reported
  TrainHooks hooks;          // of every fold's training (progress bars, fault injection)
  std::vector<CvCandidate> candidates;  // nested CV among these (empty: plain CV of the config)
  int inner_folds = 0;                  // inner folds of a nested CV (0: folds - 1, at least 2)
};

struct CvFold {
  int seed = 0;   // train.seed of the run
  int fold = 0;   // 1-based
  std::vector<std::string> test_drives;
  std::string run_dir;
  eval::Metrics test;
  int chosen = -1;               // nested: index of the candidate the inner CV picked
  std::vector<double> inner_ap;  // nested: [candidates] pooled inner AP of each
  FoldScores scores;             // the test objects; nested: the chosen candidate's inner ones
};

// AP(this) - AP(other) of two cross-validations of the same drives, each pooled over its seeds,
// with the paired drive-bootstrap 95 % CI (eval::bootstrap_ap_difference_ci).
struct CvPaired {
  std::string other;             // the other output folder
  double ap = 0, other_ap = 0;   // pooled APs
  eval::Interval difference_ci;  // of ap - other_ap
};

struct CvResult {
  std::vector<std::vector<std::string>> folds;  // [K] drive ids of each fold
  std::vector<CvFold> runs;                     // [S * K], seed-major
  eval::Evaluation pooled;                      // every test object of every seed (+ ap_ci95)
  std::vector<eval::Metrics> per_seed;          // [S] pooled over the seed's K folds
  double mean_ap = 0, std_ap = 0;               // over the S * K fold APs (std: sample, n - 1)
  int resamples = 0;
  std::optional<CvPaired> paired;               // with request.paired_with
  std::vector<CvCalibrationRow> calibration;    // nested, uncalibrated candidates: before and
                                                // after an out-of-fold calibration (cv_calibration.h)
  std::string markdown, json;                   // OUT/cv.md, OUT/cv.json
};

// The fold assignment (above) of `drives`; throws toi::Error when k < 2 or k exceeds the number
// of drives with an important object (a fold without one has no AP).
std::vector<std::vector<std::string>> make_folds(const std::vector<data::Drive>& drives, int k,
                                                 int seed);

// Every test object of a `toi cv` output folder: OUT/seed*/fold*/eval/scores.csv, read in
// order. Throws toi::Error when there is none.
std::vector<eval::ScoredObject> read_cv_scores(const std::string& out_dir);

// A candidate from "FILE" or "FILE:section.key=value,section.key=value": the file, then
// `overrides` (every candidate's), then its own. Throws toi::Error naming the spec.
CvCandidate parse_candidate(const std::string& spec, const std::vector<std::string>& overrides);

CvResult run_cross_validation(const ExperimentConfig& config, const CvRequest& request);

}  // namespace toi::train
