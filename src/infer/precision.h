#pragma once
// Which precision inference runs in: `toi predict --precision` and `toi bench`.
//   config  model.precision and infer.heads_precision as the config says
//   fp32    everything fp32: scores equal the clip model's (streaming = from scratch)
//   bf16    bf16 backbones + LSTM projection and bf16 heads (CPUs with AVX-512)
//   int8    int8 backbones (RUN/int8_calibration.json) and int8 heads (their large products,
//           activation ranges per call)
//   auto    the fastest this CPU and run support: int8 backbones when the run is calibrated
//           (else bf16 where the CPU has native bf16, else fp32); int8 heads where oneDNN
//           multiplies int8 in 32 bits (VNNI), else bf16 heads where the CPU has native bf16
//           (AVX512-BF16 or AMX), else fp32; reduced precision only from backbone_width 32 on
//           (below, fp32 is faster: measured at 1/8 width)
#include <string>

#include "config/experiment.h"

namespace toi::infer {

struct PrecisionChoice {
  std::string backbones = "fp32";  // model.precision: fp32 | bf16 | int8
  std::string heads = "fp32";      // infer.heads_precision: fp32 | bf16 | int8
  std::string reason;              // one line for the log: what was chosen and why
};

// Resolves `choice` for `config` (its model and infer sections) and the run folder (empty: no
// run, hence no calibration). Throws toi::Error on an unknown choice, or int8 for a model
// without backbones.
PrecisionChoice choose_precision(const std::string& choice, const ExperimentConfig& config, const std::string& run_dir);

// Writes the choice into config.model.precision and config.infer.heads_precision.
void apply_precision(const PrecisionChoice& choice, ExperimentConfig& config);

}  // namespace toi::infer
