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

// Reduced precision pays off only for large products: at 1/8 width (configs/tiny.yaml) `toi bench`
// measured 11.5 ms a frame in bf16 against 9.4 in fp32; at paper width 109 against 167
// (docs/inference.md).
constexpr int kReducedMinWidth = 32;

// auto's heads: int8 with VNNI (paper size, N = 10: 22 ms against 35 for bf16 heads and 52 for
// fp32, docs/inference.md), else bf16 on native bf16, else fp32; with the reason.
std::string auto_heads(const model::ModelConfig& m, std::string& reason) {
  const bool large = m.backbone_width >= kReducedMinWidth;
  if (large && model::int8_full_range()) {
    reason = ", int8 heads (VNNI on this CPU)";
    return "int8";
  }
  if (large && model::cpu_has_native_bf16()) {
    reason = ", bf16 heads (native bf16, no VNNI on this CPU)";
    return "bf16";
  }
  reason = large ? ", fp32 heads: neither VNNI nor native bf16 on this CPU"
                 : ", fp32 heads: the model is too small for reduced precision to pay (backbone_width < 32)";
  return "fp32";
}

// auto's backbones: int8 when RUN is calibrated, else bf16 on native bf16 for a large enough
// model, else fp32; with the reason.
std::string auto_backbones(const model::ModelConfig& m, bool backbones, const std::string& run_dir,
                           std::string& reason) {
  const bool native_bf16 = model::cpu_has_native_bf16();
  const bool bf16_pays = native_bf16 && m.backbone_width >= kReducedMinWidth;
  if (!backbones) {  // model.precision still sets the precision of an LSTM over the box features
    reason = "no backbones";
    return bf16_pays ? "bf16" : "fp32";
  }
  if (!run_dir.empty() && file_exists(run::calibration_path(run_dir))) {
    reason = std::string("int8 backbones (RUN is calibrated, ") +
             (model::int8_full_range() ? "8-bit activations" : "7-bit activations: no VNNI") + ")";
    return "int8";
  }
  if (bf16_pays) {
    reason = "bf16 backbones (native bf16 on this CPU; no RUN/int8_calibration.json)";
    return "bf16";
  }
  reason = native_bf16 ? "fp32 backbones (no RUN/int8_calibration.json; backbone_width < 32 is too small for bf16 to pay)"
                       : "fp32 backbones (no RUN/int8_calibration.json, no native bf16 on this CPU)";
  return "fp32";
}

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
    c.backbones = c.heads = "int8";
    c.reason = "--precision int8";
  } else if (choice == "auto") {
    std::string backbones_reason, heads_reason;
    c.backbones = auto_backbones(config.model, backbones, run_dir, backbones_reason);
    c.heads = auto_heads(config.model, heads_reason);
    c.reason = "auto: " + backbones_reason + heads_reason;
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
