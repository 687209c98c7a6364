#pragma once
// ImportanceNet: the paper's multi-fold top-down guidance network (sections 4.2-4.5, appendix
// table; DESIGN.md "Model"), with every ablation switch of ModelConfig.
//
// Notation: B clips, N (padded) objects, T frames, S = input_size, C = 8 * backbone_width
// (512 at paper size), h = w = S / 32 (10), R = roi_size (10), H = hidden (256).
//
// The forward pass is split into public STAGES, so that the streaming estimator (src/infer) can
// cache per-frame work (backbone maps, ROI features, the LSTM layer-1 input projections) and
// re-run only the cheap recurrent / attention part:
//
//   per frame    maps  = backbone_maps(kind, images)                 [K, C, h, w]
//   per object   roi   = roi_features(maps, boxes)                    [K, C, R, R]
//   per object   proj  = lstm_input_projection(stream, roi.flatten(1)) [K, 4H]
//   per clip     heads(HeadInputs{mean_t(roi) per stream, proj per stream over T, ...})
//
// forward(batch) == heads(prepare(batch)) and prepare() is made of exactly these stages, so a
// streaming result equals a from-scratch one (tested to 1e-5).
//
// What each switch removes, and what replaces it (every combination runs; a removed part's
// parameters are not created):
//   use_spatial=false   no f_{o,s}: no spatial MHSA, no DISG, no OIE spatial branch.
//   use_temporal=false  no f_{o,t}: no LSTMs, no temporal MHSA / Linear(512, 256); TRG then
//                       refines the OIE spatial embedding u instead (or the geometry embedding).
//   use_disg=false      f_{o,s} goes straight to the OIE Linear(2C*R*R, 256).
//   use_semantics=false no G backbone: DISG's scene map is the last frame's V map instead.
//   use_intention=false m = 1 everywhere (f_{i-s} = f_s).
//   use_trg=false       f_{o,t} goes straight into the OIE sum (f_{o-l} := f_{o,t}).
//   use_interaction=false  no lane feature / MHCA: f^m_{o-l} := f_{o,t}.
//   use_weighting=false    no gate MLP: p_c = 1.
//   use_geometry        + box-trajectory embedding g added to the OIE sum.
//   image_free          no backbones: objects are described by g only; + ego embedding of E.
//   box_features > 0    + hand-feature embedding h (BoxFeatureEncoder) added to the OIE sum;
//                       with image_free and use_geometry=false, h alone describes the objects;
//                       box_ensemble = K > 1: K (encoder, OIE) members, probabilities averaged.
// OIE input z = u (spatial) + f_{o-l} (TRG of the base object feature) + g + ego, each when
// present; the base object feature is f_{o,t}, else u, else g, else h. docs/model.md has the details.
#include <torch/torch.h>

#include <array>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "model/backbone.h"
#include "model/batch.h"
#include "model/config.h"
#include "model/guidance.h"
#include "model/head_inputs.h"
#include "model/int8_backbone.h"
#include "model/lstm.h"
#include "model/object_features.h"
#include "model/estimation.h"
#include "model/folded_spatial.h"

namespace toi::model {

enum class BackboneKind { kFrame, kFlow, kSemantic };  // N_V on V, N_M on M, N_G on G
// "frame" | "flow" | "semantic": the name of a kind in file paths and files (map cache, calibration).
const char* backbone_kind_name(BackboneKind kind);
enum class Stream { kFrame, kFlow };                   // the two temporal LSTM streams
// A top-down guidance factor switched off for one heads() pass (the reasons of run/explain.h):
//   kIntention    the intention mask m = 1 everywhere (as use_intention=false)
//   kSemantics    DISG reads an all-zero scene map instead of N_G(G)
//   kTrafficRule  f_{o-l} := f_{o,t}, TRG skipped (as use_trg=false)
enum class Guidance { kNone, kIntention, kSemantics, kTrafficRule };
// "intention" | "semantic" | "traffic_rule" ("none" for kNone): the reason's name.
const char* guidance_name(Guidance g);

class BaselineHeadImpl;  // model/baselines/baseline_head.h

class ImportanceNetImpl : public torch::nn::Module {
 public:
  explicit ImportanceNetImpl(const ModelConfig& config);

  // The whole network. Uses batch.frames / flows / semantic when defined, else the *_maps fields
  // (frozen mode). Scores are 0 at padded objects.
  ModelOutput forward(const ClipBatch& batch);

  // ---- stages ------------------------------------------------------------------------------
  // images: [K, 3, S, S] in [0, 1] -> [K, C, S/32, S/32] (channels-last and bf16 per config, or
  // the int8 copy when one is installed; the result is contiguous fp32). Runs `backbone_batch`
  // images per backbone call.
  torch::Tensor backbone_maps(BackboneKind kind, const torch::Tensor& images);
  // backbone_maps() of 8-bit RGB images rgb: u8 [K, S, S, 3] (contiguous), each level taken as
  // level / 255: equal to the bit to backbone_maps(rgb as [K, 3, S, S] floats / 255) (tested).
  // An int8 backbone reads the bytes through one table (Int8Backbone::forward_rgb), the others
  // from the converted floats.
  torch::Tensor backbone_maps_rgb(BackboneKind kind, const torch::Tensor& rgb);
  // maps: [M, C, h, w]; boxes: [K, 4] x1y1x2y2 input pixels; map_index: [K] int64 (which map
  // each box pools from; undefined: K == M and box k uses map k) -> [K, C, R, R].
  torch::Tensor roi_features(const torch::Tensor& maps, const torch::Tensor& boxes,
                             const torch::Tensor& map_index = {}) const;
  // roi: [K, C * R * R] flattened ROI features -> [K, 4H] = W_ih_l0 x + b_ih_l0 of that stream.
  torch::Tensor lstm_input_projection(Stream stream, const torch::Tensor& roi);
  // The precision that projection runs in at inference, from model.precision, the same for every
  // row count: bf16 with bf16; with int8 the fastest: int8 with the few-row VNNI kernel (in
  // chunks of its rows), else bf16 on a native-bf16 CPU, int8 with VNNI, else fp32
  // (docs/inference.md).
  LinearPrecision lstm_projection_precision() const;
  // heads() in parts: each [B, N, H] embedding when present, TRG's refinement and gate.
  struct HeadParts {
    torch::Tensor u, temporal, g, h, f_ol, gate_p, gate_pc;
    torch::Tensor cells;                // what u is made from that no guidance factor changes
    torch::Tensor valid_f, flat_valid;  // [B, N, 1] float; [V] int64 slots of the real objects
    // The base object feature TRG refines: f_{o,t}, else u, else g, else h.
    const torch::Tensor& base() const { return temporal.defined() ? temporal : u.defined() ? u : g.defined() ? g : h; }
  };
  // Everything after the per-frame stages -> ModelOutput ([B, N] scores, 0 at padding); `off`:
  // one guidance factor switched off for this pass (inference only; none for the baselines).
  // `keep` (off = kNone): receives the parts, for heads_without to reuse.
  ModelOutput heads(const HeadInputs& inputs, Guidance off = Guidance::kNone, HeadParts* keep = nullptr);
  // The guidance factors this config has (each one heads() can switch off), in enum order.
  std::vector<Guidance> guidance_factors() const;
  // heads(inputs, g) for each g of `factors`, computing what every pass shares once: the spatial
  // MHSA over the object cells, the temporal path, the geometry and hand-feature embeddings and
  // (with f_{o,t}) TRG; intention or semantics off recompute DISG and the OIE's spatial
  // embedding, TRG off only the OIE.
  // `parts`: those heads(inputs, kNone, &parts) kept (else computed here).
  std::vector<ModelOutput> heads_without(const HeadInputs& inputs, const std::vector<Guidance>& factors,
                                         const HeadParts* parts = nullptr);
  // The per-frame stages of forward() applied to a whole batch.
  HeadInputs prepare(const ClipBatch& batch);

  // Fits the hand-feature normalisation (model.box_norm) on the training objects' features
  // x [M, F]. No-op without box features. The statistics are buffers, saved in checkpoints.
  void fit_box_statistics(const torch::Tensor& x);
  bool has_box_features() const { return !box_encoder_.is_empty(); }
  // A Table 2 baseline (model.kind goal | zhang | li | ohnbar_visual | yolo): its head replaces
  // the paper's heads; the shared stages compute what it reads (baseline_needs).
  bool is_baseline() const { return baseline_ != nullptr; }
  // What prepare() computes, for the streaming estimator to mirror: ROI means over T, LSTM
  // layer-1 projections, the M stream besides V, semantic_maps (from G, or the last V map).
  bool computes_roi_mean() const { return spatial_; }
  bool computes_projection() const { return temporal_; }
  bool computes_flow() const { return flow_; }
  bool computes_scene() const { return disg_; }
  // Whether heads() now runs the folded spatial path (model.fold_heads, eval mode, no grad).
  bool folds_spatial() const;

  // ---- int8 backbones (model.precision int8; model/int8_backbone.h) --------------------------
  // Installs int8 copies of the backbones made from their current weights, one per kind in
  // `ranges` (each kind this config has must be there); backbone_maps() then runs them.
  void set_int8_backbones(const std::map<BackboneKind, BackboneRanges>& ranges, bool full_range);
  void clear_int8_backbones();
  bool has_int8_backbones() const;
  // What the installed int8 backbones were made from (ranges, activation levels): part of the
  // frozen-map cache key; "" without int8 backbones.
  const std::string& int8_signature() const { return int8_signature_; }
  // Widens `ranges` by the activations of the `kind` backbone's fp32 graph on images
  // [K, 3, S, S] in [0, 1], normalised and laid out as backbone_maps() feeds them (calibration).
  void record_backbone_ranges(BackboneKind kind, const torch::Tensor& images, BackboneRanges& ranges);
  // ImageNet normalisation of images [K, 3, S, S] in [0, 1] (what a backbone sees).
  static torch::Tensor normalise(const torch::Tensor& images);
  // normalise() of each 8-bit level / 255, per channel: the same float operations.
  static const LevelValues& level_values();

  // ---- heads' large products (infer.heads_precision int8; model/folded_spatial.h) ------------
  // The precision of the folded spatial path's products at inference (model.fold_heads, eval
  // mode, no grad): kFp32 by default, kInt8 or kBf16 for speed. With either, on a CPU with native
  // bf16, the temporal LSTMs' recurrences run their products in bf16 too (Lstm
  // set_recurrent_precision). The rest of heads() is unchanged.
  void set_heads_precision(LinearPrecision p);
  LinearPrecision heads_precision() const { return folded_->precision(); }

  // ---- introspection -------------------------------------------------------------------------
  const ModelConfig& config() const { return config_; }
  // The backbone of a kind, or nullptr when the config does not create it.
  ResNet18Backbone backbone(BackboneKind kind) const;
  // Top-level submodule names with their parameter counts (for `toi model-info`).
  std::vector<std::pair<std::string, int64_t>> parameters_by_module() const;

 private:
  // box_ensemble > 1: the members' logits from z without member 1's h; out.logits becomes the
  // log of their mean probabilities.
  void average_members(ModelOutput& out, const torch::Tensor& z_without_h,
                       const torch::Tensor& box_features, const torch::Tensor& valid_f);

  HeadParts head_parts(const HeadInputs& in, bool trg);
  // The spatial path in two steps: the object cells no guidance factor changes (the folded path's
  // a_s [R*R, V, 2C], else f_{o,s} [V, R*R, 2C]), then u [B, N, H] through DISG and the OIE.
  torch::Tensor spatial_cells(const HeadInputs& in, const torch::Tensor& flat_valid);
  torch::Tensor spatial_embedding(const HeadInputs& in, const torch::Tensor& cells, const torch::Tensor& flat_valid);
  void traffic_rule(const HeadInputs& in, HeadParts& p);  // f_{o-l} and the gate from p.base()
  static HeadInputs without_semantics(const HeadInputs& in);  // an all-zero scene map
  // u with each DISG factor of `factors` off (undefined for the others), from p's cells.
  std::vector<torch::Tensor> guided_embeddings(const HeadInputs& in, const HeadParts& p,
                                               const std::vector<Guidance>& factors);
  ModelOutput finish(const HeadParts& p, const HeadInputs& in);  // z -> OIE -> scores

  void build_network(const ModelConfig& config);   // the paper's parts, per switch
  void build_baseline(const ModelConfig& config);  // backbones a baseline reads + its head

  ModelConfig config_;
  bool spatial_ = false, temporal_ = false, disg_ = false, geometry_ = false;
  bool flow_ = false;              // the M stream (flow backbone) is computed
  bool scene_from_frame_ = false;  // semantic_maps := the last frame's V map (baselines)
  std::shared_ptr<BaselineHeadImpl> baseline_;
  ResNet18Backbone frame_backbone_{nullptr}, flow_backbone_{nullptr}, semantic_backbone_{nullptr};
  std::array<std::shared_ptr<const Int8Backbone>, 3> int8_;  // per BackboneKind, when installed
  std::string int8_signature_;
  ObjectFeatureExtractor ofe_{nullptr};
  DriverIntentionSemanticsGuidance disg_module_{nullptr};
  TrafficRuleGuidance trg_{nullptr};
  GeometryEncoder geometry_encoder_{nullptr};
  BoxFeatureEncoder box_encoder_{nullptr};
  // Members 2..K of a box_ensemble (member 1 is box_encoder_ + oie_).
  std::vector<BoxFeatureEncoder> member_encoders_;
  std::vector<ObjectImportanceEstimation> member_oies_;
  EgoEncoder ego_encoder_{nullptr};
  ObjectImportanceEstimation oie_{nullptr};
  std::shared_ptr<FoldedSpatialPath> folded_ = std::make_shared<FoldedSpatialPath>();  // inference only
};
TORCH_MODULE(ImportanceNet);

// model.device as a torch::Device (cuda: the local rank's GPU, `local_rank` modulo the GPUs).
// Throws toi::Error for cuda when this LibTorch was built without CUDA or sees no GPU.
torch::Device device_of(const ModelConfig& config, int local_rank = 0);

// A copy of `net` (same config, same parameter and buffer values) with every floating parameter
// and buffer in `dtype`, in eval mode. For inference in bf16: under bf16 autocast the copy's
// heads() run the large products on bf16 weights without casting 176 M weights every call
// (LayerNorm and the masked attentions still run in fp32, see fp32_ops.h).
ImportanceNet converted_copy(const ImportanceNet& net, torch::ScalarType dtype);

// Sets a net's heads precision (ImportanceNetImpl::set_heads_precision) for a scope and restores
// the one before: what a caller that shares the net (the streaming estimator) uses.
class HeadsPrecisionScope {
 public:
  HeadsPrecisionScope(ImportanceNetImpl& net, LinearPrecision p) : net_(net), was_(net.heads_precision()) {
    net.set_heads_precision(p);
  }
  ~HeadsPrecisionScope() { net_.set_heads_precision(was_); }
  HeadsPrecisionScope(const HeadsPrecisionScope&) = delete;
  HeadsPrecisionScope& operator=(const HeadsPrecisionScope&) = delete;

 private:
  ImportanceNetImpl& net_;
  LinearPrecision was_;
};

// Turns the model's precision setting into a CPU autocast scope (bf16) for the heavy stages.
class PrecisionScope {
 public:
  explicit PrecisionScope(const std::string& precision);
  ~PrecisionScope();
  PrecisionScope(const PrecisionScope&) = delete;
  PrecisionScope& operator=(const PrecisionScope&) = delete;

 private:
  bool enabled_ = false, was_enabled_ = false;
  at::ScalarType was_dtype_ = at::kBFloat16;
};

}  // namespace toi::model
