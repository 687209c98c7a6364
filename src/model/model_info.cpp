#include "model/model_info.h"

#include "model/baselines/baseline_head.h"
#include "model/importance_net.h"

namespace toi::model {
namespace {

// Multiply-adds of a k x k convolution with `out_size` x `out_size` outputs.
double conv_macs(int64_t in, int64_t out, int64_t k, int64_t out_size) {
  return static_cast<double>(in) * out * k * k * out_size * out_size;
}
// Multiply-adds of attention with `lq` queries and `lk` keys of width e (projections included).
double attention_macs(double lq, double lk, double e) { return 2 * lq * e * e + 2 * lk * e * e + 2 * lq * lk * e; }

}  // namespace

double resnet18_macs(int64_t w, int64_t s) {
  double macs = conv_macs(3, w, 7, s / 2);
  int64_t in = w, size = s / 4;
  for (int stage = 0; stage < 4; ++stage) {
    const int64_t out = w << stage;
    if (stage > 0) size /= 2;
    macs += conv_macs(in, out, 3, size) + 3 * conv_macs(out, out, 3, size);
    if (in != out) macs += conv_macs(in, out, 1, size);
    in = out;
  }
  return macs;
}

namespace {

// One counted part of a clip: its name in flops_per_clip, what bounds it at inference (a
// HeadsPart kind; "" for the backbones and the LSTM projection, which the bench times as stages
// of their own), its FLOPs and, for a read-bound part, the weights it reads once. A name may come
// in parts of different kinds (an attention's projections and its scores).
struct CountedPart {
  std::string name, kind;
  double flops = 0, weights = 0;
};

// The one place the FLOPs of a clip are counted: flops_per_clip sums them by name, heads_parts
// by kind.
std::vector<CountedPart> counted_parts(const ModelConfig& c, int64_t t, int64_t n, bool inference) {
  std::vector<CountedPart> parts;
  if (is_table2_kind(c.kind)) {
    const BaselineNeeds needs = baseline_needs(c);
    const double images = needs.images() ? (needs.flow ? 2.0 : 1.0) * t : 0.0;
    parts.push_back({"backbones", "", 2.0 * images * resnet18_macs(c.backbone_width, c.input_size)});
    for (const auto& [name, f] : baseline_head_flops(c, t, n))
      parts.push_back({name, name == "lstm_projection" ? "" : "small", f});
    return parts;
  }
  const bool spatial = c.use_spatial && !c.image_free, temporal = c.use_temporal && !c.image_free;
  const bool disg = spatial && c.use_disg;
  const bool geometry = c.use_geometry || c.image_free || (!spatial && !temporal);
  const double ch = 8.0 * c.backbone_width, cells = static_cast<double>(c.roi_size) * c.roi_size;
  const double map_cells = (c.input_size / 32.0) * (c.input_size / 32.0), h = c.hidden;
  auto add = [&](const char* name, const char* kind, double macs, double weights = 0) {
    parts.push_back({name, kind, 2.0 * macs, weights});
  };
  const double images = (spatial || temporal ? 2.0 * t : 0.0) + (disg && c.use_semantics ? 1.0 : 0.0);
  add("backbones", "", images * resnet18_macs(c.backbone_width, c.input_size));
  // Folded (model/folded_spatial.h): no output projection of the spatial attention nor of DISG's,
  // and the OIE linear reads [a_d, a_s] (twice the inputs with DISG).
  const bool folded = inference && c.fold_heads && spatial;
  const double e = 2 * ch;
  if (spatial) {  // Q, K, V (and the output projection unless folded), then the scores and P V
    add("spatial_attention", "products", n * (folded ? 3.0 : 4.0) * cells * e * e);
    add("spatial_attention", "attention", n * 2 * cells * cells * e);
  }
  if (disg) {  // the 1x1 conv and the keys / values once a clip; the query (and output) per object
    add("disg", "products", ch * e * map_cells + 2 * map_cells * e * e + n * (folded ? 1.0 : 2.0) * cells * e * e);
    add("disg", "attention", n * 2 * cells * map_cells * e);
  }
  if (spatial) {
    const double inputs = (folded && disg ? 2.0 : 1.0) * e * cells;
    add("oie_spatial_linear", "read", n * inputs * h, inputs * h);
  }
  if (temporal) {
    add("lstm_projection", "", 2.0 * n * t * ch * cells * 4 * h);
    add("lstm_recurrence", "recurrence", 2.0 * n * t * (4 * h * h * (2 * c.lstm_layers - 1)));
    add("temporal_attention", "small", attention_macs(n, n, 2 * h) + n * 2 * h * h);
  }
  if (c.use_trg && c.use_interaction) add("trg", "small", n * 2.0 * c.lanes * c.lane_points * h + attention_macs(n, n, h));
  if (c.use_trg && c.use_weighting) add("trg_gate", "small", n * h);
  if (geometry) add("geometry", "small", n * (t * 8.0 * 64 + 128.0 * h));
  add("oie_mlp", "small", n * (h * c.oie_hidden + c.oie_hidden * 2.0));
  return parts;
}

}  // namespace

std::vector<std::pair<std::string, double>> flops_per_clip(const ModelConfig& c, int64_t t, int64_t n, bool inference) {
  std::vector<std::pair<std::string, double>> out;  // a name's parts lie next to each other
  for (const CountedPart& p : counted_parts(c, t, n, inference)) {
    if (!out.empty() && out.back().first == p.name)
      out.back().second += p.flops;
    else
      out.emplace_back(p.name, p.flops);
  }
  return out;
}

std::vector<HeadsPart> heads_parts(const ModelConfig& c, int64_t t, int64_t n) {
  std::vector<HeadsPart> out{{"products"}, {"attention"}, {"read"}, {"recurrence"}, {"small"}};
  for (const CountedPart& p : counted_parts(c, t, n, /*inference=*/true))
    for (HeadsPart& kind : out)
      if (kind.kind == p.kind) {
        kind.flops += p.flops;
        kind.weights += p.weights;
      }
  return out;
}

ModelInfo describe_model(const ModelConfig& config, int64_t clip_length, int64_t objects) {
  ModelInfo info;
  info.clip_length = clip_length;
  info.objects = objects;
  {
    torch::NoGradGuard no_grad;
    ModelConfig build = config;
    build.pretrained.clear();  // counting needs no weights
    ImportanceNet net(build);
    info.params_by_module = net->parameters_by_module();
    for (const auto& [name, count] : info.params_by_module) info.params_total += count;
  }
  info.flops_by_part = flops_per_clip(config, clip_length, objects);
  for (const auto& [name, f] : info.flops_by_part) info.flops_per_clip += f;
  info.switches = {{"use_spatial", config.use_spatial},     {"use_temporal", config.use_temporal},
                   {"use_disg", config.use_disg},           {"use_semantics", config.use_semantics},
                   {"use_intention", config.use_intention}, {"use_trg", config.use_trg},
                   {"use_interaction", config.use_interaction}, {"use_weighting", config.use_weighting},
                   {"use_geometry", config.use_geometry},   {"image_free", config.image_free}};
  return info;
}

}  // namespace toi::model
