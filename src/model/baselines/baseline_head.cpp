#include "model/baselines/baseline_head.h"

#include "core/error.h"
#include "model/baselines/goal.h"
#include "model/baselines/li.h"
#include "model/baselines/ohnbar_visual.h"
#include "model/baselines/yolo_prior.h"
#include "model/baselines/zhang.h"

namespace toi::model {

bool is_table2_kind(const std::string& kind) {
  return kind == "goal" || kind == "zhang" || kind == "li" || kind == "ohnbar_visual" || kind == "yolo";
}

BaselineNeeds baseline_needs(const ModelConfig& c) {
  BaselineNeeds n;
  if (c.image_free || c.kind == "yolo") return n;
  if (c.kind == "goal") n.projection = n.flow = true;
  if (c.kind == "zhang" || c.kind == "ohnbar_visual") n.roi_mean = n.scene = true;
  if (c.kind == "li") n.roi_mean = true;
  return n;
}

std::shared_ptr<BaselineHeadImpl> make_baseline_head(const ModelConfig& c, int64_t channels) {
  if (c.kind == "goal") return std::make_shared<GoalHeadImpl>(c, channels);
  if (c.kind == "zhang") return std::make_shared<ZhangHeadImpl>(c, channels);
  if (c.kind == "li") return std::make_shared<LiHeadImpl>(c, channels);
  if (c.kind == "ohnbar_visual") return std::make_shared<OhnBarVisualHeadImpl>(c, channels);
  if (c.kind == "yolo") return std::make_shared<YoloPriorHeadImpl>(c);
  throw Error("model.kind=" + c.kind + " is not a Table 2 network baseline (goal | zhang | li | ohnbar_visual | yolo)");
}

std::vector<std::pair<std::string, double>> baseline_head_flops(const ModelConfig& c, int64_t t, int64_t n) {
  const BaselineNeeds needs = baseline_needs(c);
  const double ch = 8.0 * c.backbone_width, roi = ch * c.roi_size * c.roi_size, h = c.hidden;
  const double oh = c.oie_hidden, k = c.future_frames, g = c.goal_hidden, nodes = n + 1.0;
  const double geometry = n * (t * 8.0 * 64 + 128.0 * h);
  std::vector<std::pair<std::string, double>> parts;
  auto add = [&](const char* name, double macs) { parts.emplace_back(name, 2.0 * macs); };
  if (c.kind == "goal") {
    if (needs.projection) {
      add("lstm_projection", 2.0 * n * t * roi * 4 * h);
      add("lstm_recurrence", 2.0 * n * t * 4 * h * h);
      add("object", n * 3 * h * h);
    }
    add("geometry", geometry);
    add("goal", (2 + 2 * k) * g + g * g);
    add("head", n * ((h + g) * oh + 2 * oh));
  } else if (c.kind == "zhang") {
    add("nodes", needs.roi_mean ? n * roi * h + ch * h : geometry);
    add("graph", c.graph_layers * (3 * nodes * h * h + 2 * nodes * nodes * h));
    add("head", n * (2 * h * oh + 2 * oh));
  } else if (c.kind == "li") {
    add("nodes", geometry + (needs.roi_mean ? n * roi * h : 0.0) + 2 * h);
    add("graph_attention", c.graph_layers * (4 * nodes * h * h + 2 * nodes * nodes * h));
    add("heads", n * (2 * h * oh + 2 * oh) + h * (3 + 2 * k));
  } else if (c.kind == "ohnbar_visual") {
    if (needs.roi_mean) add("visual", n * roi * h + ch * h);
    if (c.box_features > 0) add("attributes", n * (c.box_features * h + h * h));
    add("head", n * (h * oh + 2 * oh));
  } else if (c.kind == "yolo") {
    add("mlp", n * (6.0 * 16 + 16 * 2));
  }
  return parts;
}

ModelOutput output_of(const torch::Tensor& logits, const torch::Tensor& valid) {
  ModelOutput out;
  out.logits = logits;
  out.scores = torch::softmax(logits, 2).select(2, 1) * valid.to(torch::kFloat);
  return out;
}

torch::Tensor last_box_features(const torch::Tensor& boxes, double s) {
  torch::Tensor b = boxes.select(2, boxes.size(2) - 1) / s;  // [B, N, 4]
  torch::Tensor w = (b.select(2, 2) - b.select(2, 0)).clamp_min(1e-4), h = (b.select(2, 3) - b.select(2, 1)).clamp_min(1e-4);
  torch::Tensor cx = 0.5 * (b.select(2, 0) + b.select(2, 2)), cy = 0.5 * (b.select(2, 1) + b.select(2, 3));
  return torch::stack({cx, cy, w, h, (w * h).log(), (w / h).log()}, 2);
}

torch::Tensor ego_state(const HeadInputs& in, int64_t k) {
  const int64_t b = in.valid.size(0);
  auto column = [&](const torch::Tensor& x) {
    return x.defined() ? x.to(torch::kFloat).view({b, 1}) / 10.0 : torch::zeros({b, 1});
  };
  auto future = [&](const torch::Tensor& x) {
    return x.defined() && x.size(1) == k ? x.to(torch::kFloat) / 10.0 : torch::zeros({b, k});
  };
  std::vector<torch::Tensor> parts{column(in.speed), column(in.yaw_rate)};
  if (k > 0) {
    parts.push_back(future(in.future_speed));
    parts.push_back(future(in.future_yaw_rate));
  }
  return torch::cat(parts, 1);
}

}  // namespace toi::model
