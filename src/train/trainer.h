#pragma once
// `toi train`: SGD (momentum, weight decay) over batches of clips with padded objects, a cosine
// (or constant) learning-rate schedule, BCE + focal loss, evaluation of the test split each
// epoch, and checkpoints that make a run resumable exactly.
//
// A run folder holds
//   RUN/config.yaml      the resolved experiment config
//   RUN/split.txt        the split (data::write_split)
//   RUN/checkpoint.pt    the latest checkpoint (model::save_checkpoint; atomic), written at the end
//                        of each epoch, every train.checkpoint_every steps, and on SIGINT/SIGTERM
//   RUN/metrics.jsonl    one JSON object per finished epoch (rewritten atomically from the
//                        checkpoint's history, so it always agrees with the checkpoint)
//   RUN/score_calibration.json, RUN/calibration/   with eval.calibration (train/score_calibration_fit.h)
//   RUN/backbone_maps/   frozen mode with feature_cache=disk: fp16 backbone maps (rankR/ each
//                        rank's own, in a data-parallel run)
//
// Data-parallel (request.world.size = W > 1, train/distributed.h): every rank runs this loop on
// its contiguous share of each global batch of train.batch_size clips; each rank's loss is
// averaged over the global batch's objects and the gradients are summed over the ranks, so every
// rank takes the step one process would take on the whole batch. Rank 0 alone writes the run
// folder (config, split, checkpoints, metrics.jsonl) and evaluates; every rank resumes from the
// same checkpoint, with the same W (the checkpoint records it).
//
// Determinism: for a given config, data and thread count a run is reproducible, and a resumed
// run continues bit-identically: the checkpoint holds the weights, the optimiser's momentum
// buffers, the schedule step, the clip-order PRNG state and the epoch's clip order, the epoch
// and the step within it, the running loss sums, LibTorch's CPU generator state and the history.
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "config/experiment.h"
#include "eval/metrics.h"
#include "eval/report.h"
#include "model/importance_net.h"
#include "train/distributed.h"
#include "train/run_data.h"

namespace toi::train {

struct TrainRequest {
  DataSources sources;
  std::string run_dir;
  bool resume = false;  // continue RUN/checkpoint.pt (the config must equal the run's)
  WorldInfo world{};    // this process's rank among the data-parallel ranks (default: alone)
};

struct TrainHooks {
  bool progress = true;        // progress bars on stderr
  bool handle_signals = true;  // SIGINT/SIGTERM: checkpoint at the next step and stop
  // Called after each optimiser step with the model being trained (fault tests poison it).
  std::function<void(int64_t global_step, model::ImportanceNet& net)> after_step;
};

struct EpochRecord {
  int epoch = 0;              // 1-based
  int64_t steps = 0;          // optimiser steps so far (global)
  double train_loss = 0;      // mean of the epoch's batch losses (bce + focal)
  double train_bce = 0, train_focal = 0;
  double lr = 0;              // learning rate of the epoch's last step
  bool evaluated = false;     // test metrics computed this epoch
  eval::Metrics test;         // on the test split (when evaluated)
  double seconds = 0;         // wall time of the epoch (training + evaluation)
};

struct TrainResult {
  std::vector<EpochRecord> history;
  int64_t steps = 0;         // optimiser steps done in total
  bool interrupted = false;  // stopped by a signal (checkpoint written; resume with --resume)
  int signal = 0;            // which signal
  std::string checkpoint;    // RUN/checkpoint.pt
  // Data-parallel runs: the gradient all-reduce of this process (zeros when alone).
  int world_size = 1;
  int buckets = 0;                  // flat gradient buckets
  int64_t allreduce_bytes = 0;      // bytes each rank all-reduces per step (gradients + statistics)
  double allreduce_seconds = 0;     // wall time inside the all-reduce, this run's steps
  double step_seconds = 0;          // wall time of this run's training steps (batch to update)
  int64_t steps_run = 0;            // training steps this process ran (this command)
};

// Trains any model.kind; then, with eval.calibration, fits RUN/score_calibration.json on
// out-of-fold scores of the training drives (train/score_calibration_fit.h). Throws toi::Error on
// bad inputs, and when the loss becomes NaN/Inf (the last good checkpoint is kept; the message
// names the epoch and step).
TrainResult run_training(const ExperimentConfig& config, const TrainRequest& request,
                         const TrainHooks& hooks = {});

// Refuses, before any rank starts, a data-parallel run (`world_size` > 1) of a model kind that
// trains in one process: an ensemble (its members one after another) or a box-level baseline
// (XGBoost, logistic regression, ...). Throws toi::Error naming the kind and what to do instead.
void check_data_parallel(const ExperimentConfig& config, int world_size);

// Learning rate of optimiser step `step` (0-based) of `total` (cosine: lr/2 (1 + cos(pi s/T))).
double learning_rate(const TrainConfig& config, int64_t step, int64_t total);

// One line of metrics.jsonl (NaN as null).
std::string epoch_json(const EpochRecord& record);

// The checks before a box-level baseline or an ensemble trains into run_dir: a folder is
// given, it holds no trained state of another kind, it holds none of this kind unless resumed,
// and a resumed run's config.yaml equals config_yaml. Throws toi::Error naming the file.
void check_run_folder(const std::string& run_dir, const ExperimentConfig& config, const std::string& config_yaml,
                      bool resume);

// The one-line history of a run fitted at once: epoch 1 with the test metrics (when any).
EpochRecord fitted_record(const std::vector<eval::ScoredObject>& test, double threshold, double seconds);

}  // namespace toi::train
