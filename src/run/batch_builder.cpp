#include "run/batch_builder.h"

#include <ATen/Parallel.h>

#include <algorithm>

#include "baselines/features.h"
#include "core/error.h"
#include "prep/cache.h"

namespace toi::run {
namespace {

constexpr const char* kWhere = "run::batch_builder";

// [S, S] CV_8UC3 RGB -> [3, S, S] float in [0, 1].
torch::Tensor to_chw_float(const cv::Mat& rgb, int size, const std::string& what) {
  if (rgb.type() != CV_8UC3 || rgb.rows != size || rgb.cols != size)
    throw Error(what, 0,
                "expected a " + std::to_string(size) + "x" + std::to_string(size) +
                    " 8-bit RGB image, got " + std::to_string(rgb.cols) + "x" +
                    std::to_string(rgb.rows) + " type " + std::to_string(rgb.type()));
  return rgb_to_chw_float(rgb);
}

}  // namespace

torch::Tensor rgb_to_chw_float(const cv::Mat& rgb) {
  if (rgb.empty() || rgb.type() != CV_8UC3) throw Error("rgb_to_chw_float: expected a CV_8UC3 RGB image");
  const int64_t h = rgb.rows, w = rgb.cols, plane = h * w;
  torch::Tensor out = torch::empty({3, h, w});
  float* dst = out.data_ptr<float>();
  at::parallel_for(0, h, 16, [&](int64_t begin, int64_t end) {
    for (int64_t y = begin; y < end; ++y) {
      const auto* src = rgb.ptr<uint8_t>(static_cast<int>(y));
      float* r = dst + y * w;
      for (int64_t x = 0; x < w; ++x) {
        r[x] = static_cast<float>(src[3 * x]) / 255.0f;
        r[plane + x] = static_cast<float>(src[3 * x + 1]) / 255.0f;
        r[2 * plane + x] = static_cast<float>(src[3 * x + 2]) / 255.0f;
      }
    }
  });
  return out;
}

void TrainBatch::to(torch::Device device) {
  auto move = [&](torch::Tensor& t) {
    if (t.defined()) t = t.to(device);
  };
  auto& in = inputs;
  for (torch::Tensor* t : {&in.frames, &in.flows, &in.semantic, &in.frame_maps, &in.flow_maps,
                           &in.semantic_maps, &in.boxes, &in.valid, &in.box_features, &in.lanes,
                           &in.lane_valid, &in.yaw_rate, &in.speed, &in.future_yaw_rate,
                           &in.future_speed, &labels, &weights})
    move(*t);
}

int64_t TrainBatch::num_objects() const {
  int64_t n = 0;
  for (const auto& o : objects) n += static_cast<int64_t>(o.size());
  return n;
}

InputNeeds input_needs(const model::ImportanceNet& net) {
  InputNeeds needs;
  needs.frames = !net->backbone(model::BackboneKind::kFrame).is_empty();
  needs.flows = !net->backbone(model::BackboneKind::kFlow).is_empty();
  needs.semantic = !net->backbone(model::BackboneKind::kSemantic).is_empty();
  return needs;
}

BatchBuilder::BatchBuilder(const model::ModelConfig& config,
                           const std::vector<data::Drive>& drives,
                           const prep::PreparedCache* cache)
    : input_size_(config.input_size),
      lanes_(config.lanes),
      lane_points_(config.lane_points),
      box_features_(config.box_features),
      future_frames_(config.future_frames),
      cache_(cache) {
  if (box_features_ > 0) {
    try {
      box_options_ = baselines::box_set_of_width(box_features_);
    } catch (const Error& e) {
      throw Error("config: model.box_features is " + std::to_string(box_features_) + ": " + e.what() + " (or 0: none)");
    }
  }
  for (const auto& d : drives) {
    if (d.image_width <= 0 || d.image_height <= 0)
      throw Error(d.annotation_file, 0, "drive " + d.id + " has no frame size");
    sizes_[d.id] = {d.image_width, d.image_height};
    ego_[d.id] = {d.yaw_rate_deg_s, d.forward_speed_m_s};
  }
  if (cache_) {
    if (cache_->info().input_size != input_size_)
      throw Error(cache_->dir() + "/manifest.json", 0,
                  "the cache was prepared at " + std::to_string(cache_->info().input_size) +
                      " px but model.input_size is " + std::to_string(input_size_) +
                      " (prepare again with prep.input_size=" + std::to_string(input_size_) + ")");
    if (lanes_ != prep::kMaxLanes || lane_points_ != prep::kLaneRows)
      throw Error(cache_->dir() + "/manifest.json", 0,
                  "cached lanes are " + std::to_string(prep::kMaxLanes) + " x " +
                      std::to_string(prep::kLaneRows) + " but the model expects " +
                      std::to_string(lanes_) + " x " + std::to_string(lane_points_));
  }
}

const BatchBuilder::FrameSize& BatchBuilder::frame_size(const std::string& drive_id) const {
  auto it = sizes_.find(drive_id);
  if (it == sizes_.end()) throw Error(kWhere, 0, "clip of unknown drive " + drive_id);
  return it->second;
}

torch::Tensor BatchBuilder::image(const std::string& drive_id, int frame,
                                  model::BackboneKind kind) const {
  if (!cache_)
    throw Error(kWhere, 0,
                "the model needs images but no prepared cache was given (--cache DIR, made by "
                "`toi prepare`)");
  switch (kind) {
    case model::BackboneKind::kFrame:
      return to_chw_float(cache_->rgb(drive_id, frame), input_size_,
                          cache_->path(drive_id, "rgb", frame));
    case model::BackboneKind::kFlow:
      return to_chw_float(cache_->flow(drive_id, frame), input_size_,
                          cache_->path(drive_id, "flow", frame));
    case model::BackboneKind::kSemantic:
      return to_chw_float(cache_->semantic(drive_id, frame), input_size_,
                          cache_->path(drive_id, "semantic", frame));
  }
  throw Error(kWhere, 0, "unknown backbone kind");
}

torch::Tensor BatchBuilder::box_features(const std::vector<const data::Clip*>& clips,
                                         int64_t n) const {
  torch::Tensor out = torch::zeros({static_cast<int64_t>(clips.size()), n, box_features_});
  auto a = out.accessor<float, 3>();
  for (size_t i = 0; i < clips.size(); ++i) {
    const FrameSize& size = frame_size(clips[i]->drive_id);
    baselines::FeatureTable table;
    baselines::append_clip_features(*clips[i], {size.width, size.height}, "box", box_options_, table);
    for (int64_t j = 0; j < table.rows(); ++j)
      for (int64_t f = 0; f < box_features_; ++f) a[i][j][f] = table.row(j)[f];
  }
  return out;
}

TrainBatch BatchBuilder::build(const std::vector<const data::Clip*>& clips,
                               const InputNeeds& images) const {
  if (clips.empty()) throw Error(kWhere, 0, "a batch needs at least one clip");
  const int64_t b = static_cast<int64_t>(clips.size());
  const int64_t t = static_cast<int64_t>(clips[0]->frames.size());
  int64_t n = 1;  // at least one slot, so that an object-less batch still has a shape
  for (const auto* c : clips) {
    if (static_cast<int64_t>(c->frames.size()) != t)
      throw Error(kWhere, 0, "clips of one batch differ in length (drive " + c->drive_id + ")");
    n = std::max<int64_t>(n, static_cast<int64_t>(c->objects.size()));
  }
  const float s = static_cast<float>(input_size_);

  auto boxes = torch::zeros({b, n, t, 4});
  auto valid = torch::zeros({b, n}, torch::kBool);
  auto labels = torch::zeros({b, n});
  auto weights = torch::zeros({b, n});
  auto lanes = torch::zeros({b, lanes_, lane_points_, 2});
  auto lane_valid = torch::zeros({b, lanes_}, torch::kBool);
  auto yaw = torch::zeros({b});
  auto boxes_a = boxes.accessor<float, 4>();
  auto valid_a = valid.accessor<bool, 2>();
  auto labels_a = labels.accessor<float, 2>();
  auto weights_a = weights.accessor<float, 2>();
  auto lanes_a = lanes.accessor<float, 4>();
  auto lane_valid_a = lane_valid.accessor<bool, 2>();
  auto yaw_a = yaw.accessor<float, 1>();
  const int64_t k_future = future_frames_;
  auto speed = torch::zeros({b});
  auto future_yaw = torch::zeros({b, k_future}), future_speed = torch::zeros({b, k_future});
  auto speed_a = speed.accessor<float, 1>();
  auto future_yaw_a = future_yaw.accessor<float, 2>(), future_speed_a = future_speed.accessor<float, 2>();

  TrainBatch out;
  out.objects.resize(clips.size());
  for (int64_t i = 0; i < b; ++i) {
    const data::Clip& clip = *clips[i];
    const FrameSize& size = frame_size(clip.drive_id);
    const float sx = s / static_cast<float>(size.width), sy = s / static_cast<float>(size.height);
    for (size_t j = 0; j < clip.objects.size(); ++j) {
      const data::ClipObject& o = clip.objects[j];
      if (static_cast<int64_t>(o.boxes.size()) != t)
        throw Error(kWhere, 0,
                    "object " + std::to_string(o.obj_id) + " of clip " + clip.drive_id + "@" +
                        std::to_string(clip.end_frame) + " has " + std::to_string(o.boxes.size()) +
                        " boxes, expected " + std::to_string(t));
      for (int64_t k = 0; k < t; ++k) {
        const data::Box& box = o.boxes[k];
        boxes_a[i][j][k][0] = box.x1 * sx;
        boxes_a[i][j][k][1] = box.y1 * sy;
        boxes_a[i][j][k][2] = box.x2 * sx;
        boxes_a[i][j][k][3] = box.y2 * sy;
      }
      valid_a[i][j] = true;
      labels_a[i][j] = o.label ? 1.0f : 0.0f;
      weights_a[i][j] = static_cast<float>(clip.weight);
      out.objects[i].push_back({clip.drive_id, clip.end_frame, o.obj_id, o.label});
    }
    yaw_a[i] = static_cast<float>(clip.yaw_rate_deg_s);
    // Ego motion now and over the next K frames (the last record repeats past the drive's end).
    auto ego = ego_.find(clip.drive_id);
    if (ego != ego_.end()) {
      auto at = [](const std::vector<double>& v, int64_t f) {
        return v.empty() ? 0.0f : static_cast<float>(v[static_cast<size_t>(std::clamp<int64_t>(f, 0, int64_t(v.size()) - 1))]);
      };
      const auto& [yaws, speeds] = ego->second;
      speed_a[i] = at(speeds, clip.end_frame);
      for (int64_t k = 0; k < k_future; ++k) {
        future_yaw_a[i][k] = at(yaws, clip.end_frame + 1 + k);
        future_speed_a[i][k] = at(speeds, clip.end_frame + 1 + k);
      }
    }
    if (cache_) {
      const prep::FrameLanes& fl = cache_->lanes(clip.drive_id, clip.end_frame);
      for (int l = 0; l < lanes_; ++l) {
        lane_valid_a[i][l] = fl.valid[l];
        for (int r = 0; r < lane_points_; ++r)
          for (int c = 0; c < 2; ++c) lanes_a[i][l][r][c] = fl.points[(l * lane_points_ + r) * 2 + c];
      }
    }
  }
  out.inputs.boxes = boxes;
  out.inputs.valid = valid;
  out.inputs.lanes = lanes;
  out.inputs.lane_valid = lane_valid;
  out.inputs.yaw_rate = yaw;
  out.inputs.speed = speed;
  out.inputs.future_yaw_rate = future_yaw;
  out.inputs.future_speed = future_speed;
  out.labels = labels;
  out.weights = weights;
  if (box_features_ > 0) out.inputs.box_features = box_features(clips, n);

  if (images.frames) {
    std::vector<torch::Tensor> frames, flows;
    for (const auto* c : clips)
      for (int f : c->frames) {
        frames.push_back(image(c->drive_id, f, model::BackboneKind::kFrame));
        if (images.flows) flows.push_back(image(c->drive_id, f, model::BackboneKind::kFlow));
      }
    out.inputs.frames = torch::stack(frames).view({b, t, 3, input_size_, input_size_});
    if (images.flows) out.inputs.flows = torch::stack(flows).view({b, t, 3, input_size_, input_size_});
  }
  if (images.semantic) {
    std::vector<torch::Tensor> sem;
    for (const auto* c : clips)
      sem.push_back(image(c->drive_id, c->end_frame, model::BackboneKind::kSemantic));
    out.inputs.semantic = torch::stack(sem);
  }
  return out;
}

}  // namespace toi::run
