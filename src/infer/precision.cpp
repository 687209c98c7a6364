#include "infer/precision.h"

#include "core/error.h"
#include "core/fs.h"
#include "model/int8_backbone.h"
#include "model/machine.h"
#include "run/int8_calibration.h"

namespace toi::infer {
namespace {

bool has_backbones(const model::ModelConfig& m) {
  return !m.image_free && (m.use_spatial || m.use_temporal || m.kind != "importance_net");
}

// bf16 pays off only for large products: at 1/8 width (configs/tiny.yaml) `toi bench` measured
// 11.5 ms a frame in bf16 against 9.4 in fp32; at paper width 109 against 167 (docs/inference.md).
constexpr int kBf16MinWidth = 32;

}  // namespace

PrecisionChoice choose_precision(const std::string& choice, const ExperimentConfig& config, const std::string& run_dir) {
  PrecisionChoice c;
  const bool backbones = has_backbones(config.model);
  if (choice == "config") {
    c.backbones = config.model.precision;
    c.heads = config.infer.heads_precision;
    c.reason = "as configured";
  } else if (choice == "fp32" || choice == "bf16") {
    c.backbones = c.heads = choice;
    c.reason = "--precision " + choice;
  } else if (choice == "int8") {
    if (!backbones) throw Error("--precision int8: this model has no backbones (image-free or box-level)");
    c.backbones = "int8";
    c.reason = "--precision int8";
  } else if (choice == "auto") {
    const bool calibrated = backbones && !run_dir.empty() && file_exists(run::calibration_path(run_dir));
    const bool bf16 = model::cpu_has_native_bf16() && config.model.backbone_width >= kBf16MinWidth;
    c.backbones = calibrated ? "int8" : bf16 ? "bf16" : "fp32";
    c.heads = bf16 ? "bf16" : "fp32";
    c.reason = std::string("auto: ") +
               (calibrated ? std::string("int8 backbones (RUN is calibrated, ") +
                                 (model::int8_full_range() ? "8-bit activations" : "7-bit activations: no VNNI") + ")"
                           : std::string(backbones ? "no RUN/int8_calibration.json" : "no backbones")) +
               (bf16                    ? ", native bf16 on this CPU"
                : model::cpu_has_native_bf16() ? ", fp32: the model is too small for bf16 to pay (backbone_width < 32)"
                                        : ", no native bf16 on this CPU");
  } else {
    throw Error("--precision '" + choice + "': expected auto | config | fp32 | bf16 | int8");
  }
  if (!backbones) c.backbones = config.model.precision == "int8" ? "fp32" : c.backbones;
  return c;
}

void apply_precision(const PrecisionChoice& choice, ExperimentConfig& config) {
  config.model.precision = choice.backbones;
  config.infer.heads_precision = choice.heads;
}

}  // namespace toi::infer
