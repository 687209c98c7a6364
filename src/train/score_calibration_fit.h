#pragma once
// eval.calibration (platt | isotonic) at the end of `toi train`, for every model kind: the map
// from the run's scores to calibrated probabilities (eval/score_calibration.h), fitted on
// out-of-fold scores of the run's TRAINING drives, never on its test drives:
//   RUN/calibration/            a by-drive cross-validation (train/cross_validation.h) of the
//                               run's config over its training drives (data.drives = those;
//                               eval.calibration_folds folds, capped by the drives with an
//                               important object; calibration, reasons and plots off inside);
//                               its fold runs resume like those of any `toi cv`
//   RUN/score_calibration.json  the map fitted on every out-of-fold score (atomic write)
// A random frame split (data.split=frames) trains on frames of every drive: the folds are then
// by drive over all of them. Out-of-fold scores come from models that did not see the drive they
// score, as the final model's scores of a new drive do; the final model's own training scores
// would be over-confident.
#include <string>
#include <vector>

#include "config/experiment.h"
#include "train/trainer.h"

namespace toi::train {

// Fits RUN/score_calibration.json for the run trained into request.run_dir (its split.txt gives
// the training drives). Does nothing when eval.calibration is none, or when a resumed run
// already holds the file. Throws toi::Error when fewer than 2 training drives have an important
// object, or the cross-validation is interrupted (continue with `toi train --resume`).
void fit_score_calibration(const ExperimentConfig& config, const TrainRequest& request, const TrainHooks& hooks);

// The config of the cross-validation behind it: `config` on the training `drives`, with calibration,
// reasons, plots and the bootstrap off (each fold run is an ordinary run folder).
ExperimentConfig calibration_cv_config(const ExperimentConfig& config, const std::vector<std::string>& drives);

}  // namespace toi::train
