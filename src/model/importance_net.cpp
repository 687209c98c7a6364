#include "model/importance_net.h"

#include <ATen/autocast_mode.h>

#include <algorithm>
#include <cstdio>

#include "core/error.h"
#include "model/baselines/baseline_head.h"
#include "model/machine.h"
#include "model/onednn_gemm.h"
#include "model/roi_pool.h"
#include "model/weights.h"

namespace toi::model {
namespace {

constexpr double kSpatialScale = 1.0 / 32.0;  // layer4 of ResNet18: stride 32
// ImageNet normalisation of torchvision's ResNet18 (images arrive in [0, 1]).
constexpr float kMean[3] = {0.485f, 0.456f, 0.406f};
constexpr float kStd[3] = {0.229f, 0.224f, 0.225f};

// Rows [V, ...] of the valid objects of x [B, N, ...] (row-major order); a view of x when every
// object is valid (flat_valid, from nonzero(), then lists every row in order), as in a streamed
// frame's clip, where the copies cost 0.5 ms a heads() pass at paper size.
torch::Tensor pack_valid(const torch::Tensor& x, const torch::Tensor& flat_valid) {
  const torch::Tensor rows = x.flatten(0, 1);
  return flat_valid.size(0) == rows.size(0) ? rows : rows.index_select(0, flat_valid);
}

void require(bool ok, const std::string& what) {
  if (!ok) throw Error("ImportanceNet: " + what);
}

// run(first, count) over [0, k) in runs of `batch` images, the results concatenated (k > 0).
template <typename Run>
torch::Tensor in_batches(int64_t k, int64_t batch, Run run) {
  std::vector<torch::Tensor> parts;
  for (int64_t s = 0; s < k; s += batch) parts.push_back(run(s, std::min(batch, k - s)));
  return parts.size() == 1 ? parts[0] : torch::cat(parts, 0);
}

}  // namespace

PrecisionScope::PrecisionScope(const std::string& precision) : enabled_(precision == "bf16") {
  if (!enabled_) return;
  was_enabled_ = at::autocast::is_cpu_enabled();
  was_dtype_ = at::autocast::get_autocast_cpu_dtype();
  at::autocast::set_cpu_enabled(true);
  at::autocast::set_autocast_cpu_dtype(at::kBFloat16);
}

PrecisionScope::~PrecisionScope() {
  if (!enabled_) return;
  at::autocast::set_cpu_enabled(was_enabled_);
  at::autocast::set_autocast_cpu_dtype(was_dtype_);
  if (!was_enabled_) at::autocast::clear_cache();
}

ImportanceNetImpl::ImportanceNetImpl(const ModelConfig& config) : config_(config) {
  require(config.input_size % 32 == 0 && config.input_size > 0, "input_size must be a positive multiple of 32");
  require(config.backbone_width > 0 && config.roi_size > 0 && config.hidden > 0 && config.lstm_layers > 0,
          "backbone_width, roi_size, hidden and lstm_layers must be positive");
  require(config.hidden % config.heads == 0, "hidden must be divisible by heads");
  require(config.backbone_batch > 0, "backbone_batch must be positive");
  set_gemm_backend(parse_gemm_backend(config.gemm));  // process-wide: the last net built decides
  if (is_table2_kind(config.kind)) {
    build_baseline(config);
  } else {
    build_network(config);
  }
  for (auto kind : {BackboneKind::kFrame, BackboneKind::kFlow, BackboneKind::kSemantic}) {
    ResNet18Backbone bb = backbone(kind);
    if (!bb) continue;
    if (!config.pretrained.empty()) load_torchvision_resnet18(config.pretrained, *bb);
    if (config.channels_last) {
      torch::NoGradGuard no_grad;
      for (auto& p : bb->parameters())
        if (p.dim() == 4) p.set_data(p.contiguous(at::MemoryFormat::ChannelsLast));
    }
  }
}

void ImportanceNetImpl::build_baseline(const ModelConfig& config) {
  const BaselineNeeds needs = baseline_needs(config);
  spatial_ = needs.roi_mean;
  temporal_ = needs.projection;
  flow_ = needs.flow;
  disg_ = scene_from_frame_ = needs.scene;
  const int64_t channels = 8 * static_cast<int64_t>(config.backbone_width);
  if (needs.images()) frame_backbone_ = register_module("frame_backbone", ResNet18Backbone(config.backbone_width));
  if (flow_) flow_backbone_ = register_module("flow_backbone", ResNet18Backbone(config.backbone_width));
  require(config.box_features >= 0, "box_features must be >= 0");
  if (config.box_features > 0) box_encoder_ = register_module("box_features", BoxFeatureEncoder(config));
  baseline_ = register_module("baseline", make_baseline_head(config, channels));
}

void ImportanceNetImpl::build_network(const ModelConfig& config) {
  const bool image_free = config.image_free;
  spatial_ = config.use_spatial && !image_free;
  temporal_ = config.use_temporal && !image_free;
  disg_ = spatial_ && config.use_disg;
  // Something must describe the objects: the geometry stream unless another stream does (the
  // hand features may stand alone in image-free mode).
  geometry_ = config.use_geometry || ((image_free || (!spatial_ && !temporal_)) && config.box_features == 0);
  const int64_t channels = 8 * static_cast<int64_t>(config.backbone_width);
  const int64_t cells = static_cast<int64_t>(config.roi_size) * config.roi_size;

  flow_ = spatial_ || temporal_;
  if (spatial_ || temporal_) {
    frame_backbone_ = register_module("frame_backbone", ResNet18Backbone(config.backbone_width));
    flow_backbone_ = register_module("flow_backbone", ResNet18Backbone(config.backbone_width));
  }
  if (disg_ && config.use_semantics) {
    semantic_backbone_ = register_module("semantic_backbone", ResNet18Backbone(config.backbone_width));
  }
  if (spatial_ || temporal_) {
    ModelConfig ofe_config = config;
    ofe_config.use_spatial = spatial_;
    ofe_config.use_temporal = temporal_;
    ofe_ = register_module("ofe", ObjectFeatureExtractor(ofe_config, channels));
  }
  if (disg_) disg_module_ = register_module("disg", DriverIntentionSemanticsGuidance(config, channels));
  if (config.use_trg) trg_ = register_module("trg", TrafficRuleGuidance(config));
  if (geometry_) geometry_encoder_ = register_module("geometry", GeometryEncoder(config));
  if (image_free) ego_encoder_ = register_module("ego", EgoEncoder(config));
  require(config.box_features >= 0, "box_features must be >= 0");
  if (config.box_features > 0) box_encoder_ = register_module("box_features", BoxFeatureEncoder(config));
  require(config.box_ensemble >= 1, "box_ensemble must be >= 1");
  require(config.box_ensemble == 1 || (config.box_features > 0 && !config.use_trg),
          "box_ensemble > 1 needs box_features > 0 and use_trg=false");
  oie_ = register_module("oie", ObjectImportanceEstimation(config, spatial_ ? 2 * channels * cells : 0));
  for (int k = 1; k < config.box_ensemble; ++k) {
    const std::string suffix = "_m" + std::to_string(k + 1);
    member_encoders_.push_back(register_module("box_features" + suffix, BoxFeatureEncoder(config)));
    member_oies_.push_back(register_module("oie" + suffix, ObjectImportanceEstimation(config, spatial_ ? 2 * channels * cells : 0)));
  }
}

void ImportanceNetImpl::average_members(ModelOutput& out, const torch::Tensor& z_without_h,
                                        const torch::Tensor& box_features, const torch::Tensor& valid_f) {
  std::vector<torch::Tensor> logits{out.logits};  // K x [B, N, 2]
  for (size_t k = 0; k < member_oies_.size(); ++k)
    logits.push_back(member_oies_[k]->forward(
        z_without_h + member_encoders_[k]->forward(box_features) * valid_f));
  out.member_logits = torch::stack(logits);                               // [K, B, N, 2]
  out.logits = torch::softmax(out.member_logits, 3).mean(0).clamp_min(1e-12).log();  // [B, N, 2]
}

void ImportanceNetImpl::fit_box_statistics(const torch::Tensor& x) {
  if (box_encoder_) box_encoder_->fit(x);
  for (auto& e : member_encoders_) e->fit(x);
}

const char* backbone_kind_name(BackboneKind kind) {
  switch (kind) {
    case BackboneKind::kFrame: return "frame";
    case BackboneKind::kFlow: return "flow";
    case BackboneKind::kSemantic: return "semantic";
  }
  return "unknown";
}

ResNet18Backbone ImportanceNetImpl::backbone(BackboneKind kind) const {
  switch (kind) {
    case BackboneKind::kFrame: return frame_backbone_;
    case BackboneKind::kFlow: return flow_backbone_;
    case BackboneKind::kSemantic: return semantic_backbone_;
  }
  return nullptr;
}

torch::Tensor ImportanceNetImpl::normalise(const torch::Tensor& images) {
  torch::Tensor mean = torch::tensor({kMean[0], kMean[1], kMean[2]}).view({1, 3, 1, 1});
  torch::Tensor std = torch::tensor({kStd[0], kStd[1], kStd[2]}).view({1, 3, 1, 1});
  return (images.to(torch::kFloat) - mean) / std;
}

const LevelValues& ImportanceNetImpl::level_values() {
  static const LevelValues levels = [] {
    LevelValues out;
    for (size_t c = 0; c < 3; ++c)
      for (size_t u = 0; u < 256; ++u) out[c][u] = (static_cast<float>(u) / 255.0f - kMean[c]) / kStd[c];
    return out;
  }();
  return levels;
}

void ImportanceNetImpl::set_int8_backbones(const std::map<BackboneKind, BackboneRanges>& ranges, bool full_range) {
  clear_int8_backbones();
  std::array<std::shared_ptr<const Int8Backbone>, 3> made;
  std::string signature = full_range ? "levels=255" : "levels=127";
  for (auto kind : {BackboneKind::kFrame, BackboneKind::kFlow, BackboneKind::kSemantic}) {
    ResNet18Backbone bb = backbone(kind);
    if (bb.is_empty()) continue;
    auto it = ranges.find(kind);
    require(it != ranges.end(), "set_int8_backbones: no activation ranges for one of this config's backbones");
    bb->eval();
    made[static_cast<size_t>(kind)] = std::make_shared<const Int8Backbone>(*bb, it->second, full_range);
    signature += "\n" + std::to_string(static_cast<int>(kind));
    char exact[64];  // hex floats: two calibrations that differ in any bit key different map caches
    for (const auto& r : it->second) {
      std::snprintf(exact, sizeof exact, " %a,%a", static_cast<double>(r.lo), static_cast<double>(r.hi));
      signature += exact;
    }
  }
  int8_ = std::move(made);
  int8_signature_ = std::move(signature);
}

void ImportanceNetImpl::record_backbone_ranges(BackboneKind kind, const torch::Tensor& images, BackboneRanges& ranges) {
  ResNet18Backbone bb = backbone(kind);
  require(!bb.is_empty(), "record_backbone_ranges: this config has no such backbone");
  torch::Tensor x = normalise(images);
  if (config_.channels_last) x = x.contiguous(at::MemoryFormat::ChannelsLast);
  record_ranges(*bb, x, ranges);
}

void ImportanceNetImpl::clear_int8_backbones() {
  int8_ = {};
  int8_signature_.clear();
}

bool ImportanceNetImpl::has_int8_backbones() const {
  return std::any_of(int8_.begin(), int8_.end(), [](const auto& p) { return p != nullptr; });
}

torch::Tensor ImportanceNetImpl::backbone_maps(BackboneKind kind, const torch::Tensor& images) {
  ResNet18Backbone bb = backbone(kind);
  require(!bb.is_empty(), "backbone_maps: this config has no such backbone");
  require(images.dim() == 4 && images.size(1) == 3 && images.size(2) == config_.input_size &&
              images.size(3) == config_.input_size,
          "backbone_maps: expected images [K, 3, " + std::to_string(config_.input_size) + ", " +
              std::to_string(config_.input_size) + "]");
  const std::shared_ptr<const Int8Backbone>& int8 = int8_[static_cast<size_t>(kind)];
  PrecisionScope precision(int8 ? "fp32" : config_.precision);
  if (images.size(0) == 0) {
    const int64_t cells = config_.input_size / 32;
    return torch::zeros({0, bb->out_channels(), cells, cells});
  }
  return in_batches(images.size(0), config_.backbone_batch, [&](int64_t s, int64_t n) {
    torch::Tensor x = normalise(images.narrow(0, s, n));
    if (config_.channels_last) x = x.contiguous(at::MemoryFormat::ChannelsLast);
    return int8 ? int8->forward(x) : bb->forward(x).to(torch::kFloat).contiguous();
  });
}

torch::Tensor ImportanceNetImpl::backbone_maps_rgb(BackboneKind kind, const torch::Tensor& rgb) {
  require(rgb.dim() == 4 && rgb.size(3) == 3 && rgb.scalar_type() == torch::kByte,
          "backbone_maps_rgb: expected u8 images [K, S, S, 3]");
  const std::shared_ptr<const Int8Backbone>& int8 = int8_[static_cast<size_t>(kind)];
  if (!int8 || rgb.size(0) == 0 || rgb.size(1) != config_.input_size || rgb.size(2) != config_.input_size)
    return backbone_maps(kind, rgb.permute({0, 3, 1, 2}).to(torch::kFloat).div_(255.0f).contiguous());
  return in_batches(rgb.size(0), config_.backbone_batch, [&](int64_t s, int64_t n) {
    return int8->forward_rgb(rgb.narrow(0, s, n).contiguous(), level_values());
  });
}

torch::Tensor ImportanceNetImpl::roi_features(const torch::Tensor& maps, const torch::Tensor& boxes,
                                              const torch::Tensor& map_index) const {
  return roi_pool(maps, boxes, map_index, config_.roi_size, kSpatialScale, config_.roi_mode);
}

torch::Tensor ImportanceNetImpl::lstm_input_projection(Stream stream, const torch::Tensor& roi) {
  require(temporal_, "lstm_input_projection: this config has no temporal path");
  Lstm lstm = baseline_ ? baseline_->lstm(stream == Stream::kFrame ? 0 : 1)
                        : stream == Stream::kFrame ? ofe_->frame_lstm() : ofe_->flow_lstm();
  require(!lstm.is_empty(), "lstm_input_projection: this config has no LSTM of that stream");
  PrecisionScope precision(config_.precision);  // with grad (training): autocast's bf16
  return lstm->input_projection(roi, lstm_projection_precision());
}

LinearPrecision ImportanceNetImpl::lstm_projection_precision() const {
  if (config_.precision == "bf16") return LinearPrecision::kBf16;
  if (config_.precision != "int8") return LinearPrecision::kFp32;
  // The memory-bound rule (int8 with the VNNI kernel, else bf16 on native bf16), and fp32 where
  // only 7-bit int8 would be left.
  const LinearPrecision p = memory_bound_precision(LinearPrecision::kInt8);
  return p == LinearPrecision::kInt8 && !int8_full_range() ? LinearPrecision::kFp32 : p;
}

HeadInputs ImportanceNetImpl::prepare(const ClipBatch& batch) {
  require(batch.boxes.defined() && batch.boxes.dim() == 4 && batch.boxes.size(3) == 4,
          "batch.boxes must be [B, N, T, 4]");
  require(batch.valid.defined() && batch.valid.sizes() == batch.boxes.sizes().slice(0, 2),
          "batch.valid must be [B, N] like boxes");
  HeadInputs in;
  in.boxes = batch.boxes.to(torch::kFloat);
  in.valid = batch.valid.to(torch::kBool);
  if (box_encoder_) {
    require(batch.box_features.defined() && batch.box_features.dim() == 3 &&
                batch.box_features.size(0) == in.boxes.size(0) &&
                batch.box_features.size(1) == in.boxes.size(1) &&
                batch.box_features.size(2) == config_.box_features,
            "batch.box_features must be [B, N, model.box_features]");
    in.box_features = batch.box_features;
  }
  in.lanes = batch.lanes;
  in.lane_valid = batch.lane_valid;
  in.yaw_rate = batch.yaw_rate;
  in.speed = batch.speed;
  in.future_yaw_rate = batch.future_yaw_rate;
  in.future_speed = batch.future_speed;
  if (!spatial_ && !temporal_ && !disg_) return in;

  const int64_t b = in.boxes.size(0), n = in.boxes.size(1), t = in.boxes.size(2);
  auto maps_of = [&](BackboneKind kind, const torch::Tensor& images, const torch::Tensor& maps, const char* what) {
    if (images.defined()) return backbone_maps(kind, images.flatten(0, 1));  // [B*T, C, h, w]
    require(maps.defined(), std::string("batch has neither images nor maps for ") + what);
    return maps.to(torch::kFloat).flatten(0, 1);
  };
  torch::Tensor frame_maps = maps_of(BackboneKind::kFrame, batch.frames, batch.frame_maps, "frames");
  torch::Tensor flow_maps = flow_ ? maps_of(BackboneKind::kFlow, batch.flows, batch.flow_maps, "flows") : frame_maps;
  require(frame_maps.size(0) == b * t && flow_maps.size(0) == b * t, "frames / flows must be [B, T, ...] with T of boxes");

  torch::Tensor flat_valid = in.valid.flatten().nonzero().squeeze(1);  // [V]
  torch::Tensor clip_index = flat_valid.div(n, "floor");
  const int64_t v = flat_valid.size(0);
  torch::Tensor boxes_v = pack_valid(in.boxes, flat_valid).flatten(0, 1);  // [V*T, 4]
  torch::Tensor map_index = (clip_index.unsqueeze(1) * t + torch::arange(t, torch::kLong).unsqueeze(0)).flatten();
  for (auto stream : {Stream::kFrame, Stream::kFlow}) {
    if (stream == Stream::kFlow && !flow_) continue;
    const torch::Tensor& maps = stream == Stream::kFrame ? frame_maps : flow_maps;
    torch::Tensor roi = roi_features(maps, boxes_v, map_index);  // [V*T, C, R, R]
    torch::Tensor per_object = roi.view({v, t, roi.size(1), roi.size(2), roi.size(3)});
    if (spatial_) {
      (stream == Stream::kFrame ? in.frame_roi_mean : in.flow_roi_mean) = scatter_valid(per_object.mean(1), in.valid);
    }
    if (temporal_) {
      torch::Tensor proj = lstm_input_projection(stream, roi.flatten(1)).view({v, t, -1});
      (stream == Stream::kFrame ? in.frame_projection : in.flow_projection) = scatter_valid(proj, in.valid);
    }
  }
  if (disg_) {
    if (scene_from_frame_ || !config_.use_semantics) {
      in.semantic_maps = frame_maps.view({b, t, frame_maps.size(1), frame_maps.size(2), frame_maps.size(3)}).select(1, t - 1);
    } else if (batch.semantic.defined()) {
      in.semantic_maps = backbone_maps(BackboneKind::kSemantic, batch.semantic);
    } else {
      require(batch.semantic_maps.defined(), "batch has neither semantic images nor semantic_maps");
      in.semantic_maps = batch.semantic_maps.to(torch::kFloat);
    }
  }
  return in;
}

const char* guidance_name(Guidance g) {
  switch (g) {
    case Guidance::kIntention: return "intention";
    case Guidance::kSemantics: return "semantic";
    case Guidance::kTrafficRule: return "traffic_rule";
    default: return "none";
  }
}

std::vector<Guidance> ImportanceNetImpl::guidance_factors() const {
  std::vector<Guidance> out;
  if (baseline_) return out;
  if (disg_ && config_.use_intention) out.push_back(Guidance::kIntention);
  if (disg_ && config_.use_semantics) out.push_back(Guidance::kSemantics);
  if (trg_) out.push_back(Guidance::kTrafficRule);
  return out;
}

// Sets DISG's intention mask to 1 for the scope (Guidance::kIntention).
struct IntentionOff {
  explicit IntentionOff(DriverIntentionSemanticsGuidanceImpl* disg) : disg_(disg) {
    if (disg_) disg_->set_intention_off(true);
  }
  ~IntentionOff() {
    if (disg_) disg_->set_intention_off(false);
  }
  DriverIntentionSemanticsGuidanceImpl* disg_;
};

ImportanceNetImpl::HeadParts ImportanceNetImpl::head_parts(const HeadInputs& in, bool trg) {
  HeadParts p;
  p.valid_f = in.valid.unsqueeze(2).to(torch::kFloat);
  p.flat_valid = in.valid.flatten().nonzero().squeeze(1);
  p.cells = spatial_cells(in, p.flat_valid);
  p.u = spatial_embedding(in, p.cells, p.flat_valid);
  if (temporal_) {
    p.temporal = ofe_->temporal(pack_valid(in.frame_projection, p.flat_valid), pack_valid(in.flow_projection, p.flat_valid),
                                in.valid);
  }
  if (geometry_) p.g = geometry_encoder_->forward(in.boxes) * p.valid_f;
  if (box_encoder_) p.h = box_encoder_->forward(in.box_features) * p.valid_f;
  if (trg && trg_) traffic_rule(in, p);
  return p;
}

torch::Tensor ImportanceNetImpl::spatial_cells(const HeadInputs& in, const torch::Tensor& flat_valid) {
  if (!spatial_) return {};
  const torch::Tensor frame = pack_valid(in.frame_roi_mean, flat_valid), flow = pack_valid(in.flow_roi_mean, flat_valid);
  if (folds_spatial()) return folded_->cell_heads(*ofe_, disg_ ? disg_module_.get() : nullptr, *oie_, frame, flow);
  return ofe_->spatial(frame, flow);  // f_{o,s}
}

torch::Tensor ImportanceNetImpl::spatial_embedding(const HeadInputs& in, const torch::Tensor& cells,
                                                   const torch::Tensor& flat_valid) {
  if (!spatial_) return {};
  torch::Tensor clip_index = flat_valid.div(in.valid.size(1), "floor");
  if (folds_spatial())
    return scatter_valid(folded_->embedding_from(disg_ ? disg_module_.get() : nullptr, *oie_, cells, in.semantic_maps,
                                                 in.yaw_rate, clip_index),
                         in.valid);
  torch::Tensor f_ois = disg_ ? disg_module_->forward(cells, in.semantic_maps, in.yaw_rate, clip_index) : cells;
  return scatter_valid(oie_->spatial_embedding(f_ois), in.valid);
}

void ImportanceNetImpl::traffic_rule(const HeadInputs& in, HeadParts& p) {
  require(in.lanes.defined() && in.lane_valid.defined(), "TRG needs lanes and lane_valid");
  const int64_t t = in.boxes.size(2);
  torch::Tensor lanes_rel = lanes_relative_to_objects(in.lanes.to(torch::kFloat), in.lane_valid,
                                                      in.boxes.select(2, t - 1), config_.input_size);
  TrafficRuleOutput r = trg_->forward(p.base(), lanes_rel, in.valid);
  p.f_ol = r.f_ol;
  p.gate_p = p.gate_pc = torch::Tensor();
  if (r.p.defined()) {
    p.gate_p = r.p * p.valid_f.squeeze(2);
    p.gate_pc = r.pc * p.valid_f.squeeze(2);
  }
}

ModelOutput ImportanceNetImpl::finish(const HeadParts& p, const HeadInputs& in) {
  const torch::Tensor& base = p.base();
  ModelOutput out;
  torch::Tensor z = p.f_ol.defined() ? p.f_ol : base;
  out.gate_p = p.gate_p;
  out.gate_pc = p.gate_pc;
  if (p.u.defined() && !p.u.is_same(base)) z = z + p.u;
  if (p.g.defined() && !p.g.is_same(base)) z = z + p.g;
  if (p.h.defined() && !p.h.is_same(base)) z = z + p.h;
  if (ego_encoder_) z = z + ego_encoder_->forward(in.yaw_rate.to(torch::kFloat)).unsqueeze(1) * p.valid_f;
  out.logits = oie_->forward(z);
  if (!member_oies_.empty()) average_members(out, z - p.h, in.box_features, p.valid_f);
  out.scores = torch::softmax(out.logits, 2).select(2, 1) * p.valid_f.squeeze(2);
  out.intention = intention_class(in.yaw_rate, config_.beta);
  return out;
}

ModelOutput ImportanceNetImpl::heads(const HeadInputs& in, Guidance off, HeadParts* keep) {
  if (baseline_) {
    torch::Tensor h;  // [B, N, H] hand-feature embedding (Ohn-Bar's attributes)
    if (box_encoder_) h = box_encoder_->forward(in.box_features) * in.valid.unsqueeze(2).to(torch::kFloat);
    ModelOutput out = baseline_->forward(in, h);
    out.intention = intention_class(in.yaw_rate, config_.beta);
    return out;
  }
  if (off == Guidance::kSemantics && in.semantic_maps.defined()) return heads(without_semantics(in));
  IntentionOff intention(off == Guidance::kIntention ? disg_module_.get() : nullptr);
  HeadParts p = head_parts(in, off != Guidance::kTrafficRule);
  if (keep && off == Guidance::kNone) *keep = p;
  return finish(p, in);
}

HeadInputs ImportanceNetImpl::without_semantics(const HeadInputs& in) {
  HeadInputs out = in;
  if (in.semantic_maps.defined()) out.semantic_maps = torch::zeros_like(in.semantic_maps);
  return out;
}

std::vector<torch::Tensor> ImportanceNetImpl::guided_embeddings(const HeadInputs& in, const HeadParts& p,
                                                                const std::vector<Guidance>& factors) {
  std::vector<torch::Tensor> out(factors.size());
  const auto changes_disg = [](Guidance g) { return g == Guidance::kIntention || g == Guidance::kSemantics; };
  if (!spatial_ || !disg_) return out;
  if (!folds_spatial()) {
    for (size_t k = 0; k < factors.size(); ++k) {
      if (!changes_disg(factors[k])) continue;
      IntentionOff intention(factors[k] == Guidance::kIntention ? disg_module_.get() : nullptr);
      out[k] = spatial_embedding(factors[k] == Guidance::kSemantics ? without_semantics(in) : in, p.cells, p.flat_valid);
    }
    return out;
  }
  std::vector<torch::Tensor> tokens;  // the scene each DISG factor leaves, through one OIE product
  std::vector<size_t> which;
  for (size_t k = 0; k < factors.size(); ++k) {
    if (!changes_disg(factors[k])) continue;
    IntentionOff intention(factors[k] == Guidance::kIntention ? disg_module_.get() : nullptr);
    tokens.push_back(folded_->scene_tokens(
        *disg_module_, factors[k] == Guidance::kSemantics ? without_semantics(in).semantic_maps : in.semantic_maps,
        in.yaw_rate));
    which.push_back(k);
  }
  if (tokens.empty()) return out;
  const torch::Tensor clip_index = p.flat_valid.div(in.valid.size(1), "floor");
  const auto u = folded_->embeddings_from(disg_module_.get(), *oie_, p.cells, tokens, clip_index);
  for (size_t i = 0; i < which.size(); ++i) out[which[i]] = scatter_valid(u[i], in.valid);
  return out;
}

std::vector<ModelOutput> ImportanceNetImpl::heads_without(const HeadInputs& in, const std::vector<Guidance>& factors,
                                                         const HeadParts* parts) {
  std::vector<ModelOutput> out;
  if (baseline_) {
    for (size_t k = 0; k < factors.size(); ++k) out.push_back(heads(in, factors[k]));
    return out;
  }
  const HeadParts all = parts ? *parts : head_parts(in, true);
  const std::vector<torch::Tensor> guided = guided_embeddings(in, all, factors);  // u per factor (DISG's)
  for (size_t k = 0; k < factors.size(); ++k) {
    HeadParts p = all;
    if (factors[k] == Guidance::kTrafficRule) {
      p.f_ol = p.gate_p = p.gate_pc = torch::Tensor();
    } else if (guided[k].defined()) {
      p.u = guided[k];
      if (trg_ && !p.temporal.defined()) traffic_rule(in, p);  // TRG refines u when there is no f_{o,t}
    }
    out.push_back(finish(p, in));
  }
  return out;
}

ModelOutput ImportanceNetImpl::forward(const ClipBatch& batch) { return heads(prepare(batch)); }

void ImportanceNetImpl::set_heads_precision(LinearPrecision p) {
  folded_->set_precision(p);
  const LinearPrecision recurrence = folded_->bf16_small_products() ? LinearPrecision::kBf16 : LinearPrecision::kFp32;
  if (!ofe_) return;
  for (Lstm lstm : {ofe_->frame_lstm(), ofe_->flow_lstm()})
    if (lstm) lstm->set_recurrent_precision(recurrence);
}

bool ImportanceNetImpl::folds_spatial() const {
  return config_.fold_heads && spatial_ && !baseline_ && !is_training() && !torch::GradMode::is_enabled();
}

torch::Device device_of(const ModelConfig& config, int local_rank) {
  if (config.device == "cpu") return torch::kCPU;
  if (config.device != "cuda")
    throw Error("model.device: '" + config.device + "' (expected cpu | cuda)");
  if (!torch::cuda::is_available())
    throw Error("model.device=cuda: this LibTorch has no CUDA (or sees no GPU); use model.device=cpu, "
                "or build toi against a CUDA LibTorch (docs/training.md)");
  const int gpus = static_cast<int>(torch::cuda::device_count());
  return torch::Device(torch::kCUDA, static_cast<c10::DeviceIndex>(local_rank % gpus));
}

ImportanceNet converted_copy(const ImportanceNet& net, torch::ScalarType dtype) {
  ImportanceNet copy(net->config());
  torch::NoGradGuard no_grad;
  const auto from_params = net->named_parameters(true);
  for (auto& p : copy->named_parameters(true)) p.value().copy_(from_params[p.key()]);
  const auto from_buffers = net->named_buffers(true);
  for (auto& b : copy->named_buffers(true)) b.value().copy_(from_buffers[b.key()]);
  copy->to(dtype);
  copy->eval();
  return copy;
}

std::vector<std::pair<std::string, int64_t>> ImportanceNetImpl::parameters_by_module() const {
  std::vector<std::pair<std::string, int64_t>> out;
  for (const auto& child : named_children()) {
    if (child.value().get() == baseline_.get()) {  // a baseline head: its own parts
      for (const auto& part : baseline_->named_children()) {
        int64_t count = 0;
        for (const auto& p : part.value()->parameters()) count += p.numel();
        out.emplace_back("baseline." + part.key(), count);
      }
      int64_t own = 0;  // parameters registered on the head itself (Zhang's global token)
      for (const auto& p : baseline_->named_parameters(false)) own += p.value().numel();
      if (own > 0) out.emplace_back("baseline", own);
      continue;
    }
    int64_t count = 0;
    for (const auto& p : child.value()->parameters()) count += p.numel();
    out.emplace_back(child.key(), count);
  }
  return out;
}

}  // namespace toi::model
