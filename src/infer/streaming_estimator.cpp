#include "infer/streaming_estimator.h"

#include "eval/smoothing.h"
#include "run/explain.h"

#include <ATen/Parallel.h>

#include <algorithm>
#include <chrono>
#include <map>
#include <set>

#include "core/error.h"
#include "data/dataset.h"
#include "infer/clip_mean.h"
#include "run/batch_builder.h"
#include "prep/flow.h"
#include "prep/lanes.h"

namespace toi::infer {

namespace {

using Clock = std::chrono::steady_clock;
double ms_since(Clock::time_point start) {
  return std::chrono::duration<double, std::milli>(Clock::now() - start).count();
}

std::array<float, 4> box_key(const torch::TensorAccessor<float, 1>& b) { return {b[0], b[1], b[2], b[3]}; }

// The model's intention class of E: +1 left, 0 straight, -1 right.
int intention_of(double yaw_rate_deg_s, double beta) {
  return static_cast<int>(
      model::intention_class(torch::tensor({static_cast<float>(yaw_rate_deg_s)}), beta)[0].item<int64_t>());
}

// An 8-bit RGB image [S, S] as the u8 tensor [1, S, S, 3] backbone_maps_rgb reads (its bytes,
// without a copy when they are continuous; the tensor lives no longer than the call).
torch::Tensor rgb_bytes(const cv::Mat& rgb) {
  if (rgb.type() != CV_8UC3) throw Error("StreamingEstimator: expected a CV_8UC3 RGB image");
  if (rgb.isContinuous()) return torch::from_blob(rgb.data, {1, rgb.rows, rgb.cols, 3}, torch::kByte);
  const cv::Mat copy = rgb.clone();
  return torch::from_blob(copy.data, {1, copy.rows, copy.cols, 3}, torch::kByte).clone();
}

}  // namespace

void set_batch_lanes(model::ClipBatch& batch, const prep::FrameLanes& lanes) {
  batch.lanes = torch::from_blob(const_cast<float*>(lanes.points.data()), {1, prep::kMaxLanes, prep::kLaneRows, 2})
                    .clone();
  batch.lane_valid = torch::zeros({1, prep::kMaxLanes}, torch::kBool);
  auto valid = batch.lane_valid.accessor<bool, 2>();
  for (int l = 0; l < prep::kMaxLanes; ++l) valid[0][l] = lanes.valid[l];
}

StreamingEstimator::StreamingEstimator(model::ImportanceNet net, const data::DataConfig& data,
                                       const prep::PrepConfig& prep, const InferConfig& infer)
    : net_(std::move(net)), data_(data), prep_(prep), infer_(infer) {
  const auto& mc = net_->config();
  if (mc.input_size != prep_.input_size)
    throw Error("model.input_size (" + std::to_string(mc.input_size) + ") and prep.input_size (" +
                std::to_string(prep_.input_size) + ") differ: the model expects its own input size");
  if (data_.clip_length < 1) throw Error("data.clip_length: expected at least 1");
  if (mc.lanes != prep::kMaxLanes || mc.lane_points != prep::kLaneRows)
    throw Error("model.lanes x model.lane_points must be " + std::to_string(prep::kMaxLanes) + " x " +
                std::to_string(prep::kLaneRows) + " (prep's lane tensor)");
  // What the net's prepare() computes (also for the Table 2 baselines, model/baselines).
  backbones_ = !net_->backbone(model::BackboneKind::kFrame).is_empty();
  spatial_ = net_->computes_roi_mean();
  temporal_ = net_->computes_projection();
  disg_ = net_->computes_scene();
  flow_stream_ = net_->computes_flow();
  needs_semantic_ = !net_->backbone(model::BackboneKind::kSemantic).is_empty();
  net_->eval();
  if (infer_.heads_precision == "bf16") heads_net_ = model::converted_copy(net_, torch::kBFloat16);
  flow_ = std::make_unique<prep::FlowEstimator>(prep_.flow, prep_.input_size);
  lanes_ = std::make_unique<prep::LaneDetector>(prep_.lane);
  reset();
}

StreamingEstimator::~StreamingEstimator() = default;

void StreamingEstimator::reset() {
  next_frame_ = 0;
  width_ = height_ = 0;
  ring_.clear();
  semantic_map_ = torch::Tensor();
  history_ = data::Drive{};
  history_.id = "stream";
  history_.annotation_file = "stream";
  flow_->reset();
  lanes_->reset();
  times_ = {};
  smoother_.reset();
  if (net_->config().smooth > 0) smoother_ = std::make_unique<eval::TrackScoreSmoother>(net_->config().smooth);
}

void StreamingEstimator::update_history(int frame, const std::vector<TrackedBox>& objects, double yaw_rate) {
  for (const auto& o : objects) history_.rows.push_back({frame, o.track_id, o.box, std::max(0, o.label)});
  history_.yaw_rate_deg_s.push_back(yaw_rate);
  history_.num_frames = frame + 1;
  // Prune what build_clip can no longer use. This runs before the clip of `frame` itself is
  // built, and the clip of any frame t' >= frame covers frames >= w = t' - T + 1 >= frame - T + 1.
  // A box at frame o < w is a track's nearest box for a clip frame f >= w only if it is the
  // track's last usable box before w (anything older is farther than that one), and only if
  // f - o <= T - 1 (the track's box at t' is at most T - 1 away; ties go to the earlier box).
  const int T = data_.clip_length;
  const int window_start = frame - T + 1;  // first clip frame of THIS push (later ones start later)
  const bool skip = data_.degenerate == "skip";
  auto usable = [&](const data::AnnotationRow& r) { return !(skip && data::too_small(r.box, data_.min_box_px)); };
  std::map<int, int> last_usable_before;  // obj_id -> frame of its last usable box before window_start
  for (const auto& r : history_.rows)
    if (r.frame < window_start && usable(r)) last_usable_before[r.obj_id] = std::max(last_usable_before[r.obj_id], r.frame);
  std::vector<data::AnnotationRow> kept;
  kept.reserve(history_.rows.size());
  for (const auto& r : history_.rows) {
    if (r.frame >= window_start) {
      kept.push_back(r);
      continue;
    }
    auto it = last_usable_before.find(r.obj_id);
    if (it != last_usable_before.end() && r.frame == it->second && window_start - r.frame <= T - 1 && usable(r))
      kept.push_back(r);
  }
  history_.rows.swap(kept);  // still sorted by (frame, obj_id)
}

FrameResult StreamingEstimator::push(const StreamFrame& in) {
  torch::NoGradGuard no_grad;
  const auto start = Clock::now();
  times_ = {};
  const int frame = next_frame_;
  validate(in, frame);
  const prep::FrameLanes& lanes = frame_inputs(in);  // V, M: [S, S] RGB; L
  ring_.push_back(backbone_slot(in, frame));         // N_V(V), N_M(M): [C, h, w]; N_G(G)
  while (static_cast<int>(ring_.size()) > data_.clip_length) ring_.pop_front();
  update_history(frame, in.objects, in.yaw_rate_deg_s);
  ++next_frame_;

  FrameResult result = lane_result(frame, lanes);
  const std::optional<data::Clip> clip = clip_of(frame, in, result);
  if (clip) {
    model::HeadInputs heads_in = head_inputs(*clip, lanes);  // boxes [1, N, T, 4], L, E
    if (spatial_ || temporal_) {
      cache_rois(*clip, heads_in.boxes[0]);
      gather_features(*clip, heads_in);
    }
    score_objects(*clip, in, heads_in, result);
    std::vector<double> raw;  // the model's own scores, which the reasons explain
    for (const auto& o : result.objects) raw.push_back(o.score);
    smooth(result);
    calibrate(result);
    explain_objects(*clip, heads_in, raw, result);
  }
  times_.total_ms = ms_since(start);
  times_.other_ms = std::max(0.0, times_.total_ms - times_.staged_ms());
  return result;
}

size_t StreamingEstimator::cached_rois() const {
  size_t n = 0;
  for (const auto& slot : ring_) n += slot.rois.size();
  return n;
}

size_t StreamingEstimator::tracks_held() const {
  std::set<int> ids;
  for (const auto& r : history_.rows) ids.insert(r.obj_id);
  return ids.size();
}

void StreamingEstimator::explain_objects(const data::Clip& clip, const model::HeadInputs& heads_in,
                                         const std::vector<double>& raw, FrameResult& result) {
  times_.reasons_ms = 0;
  std::vector<int64_t> important;  // slots of the objects scored important: the only ones explained
  for (size_t o = 0; o < result.objects.size(); ++o)
    if (result.objects[o].important) important.push_back(static_cast<int64_t>(o));
  if (!infer_.reasons || important.empty()) return;
  const auto t0 = Clock::now();
  std::vector<baselines::CueAttribution> attributions;  // [important]
  std::vector<std::string> reasons;
  if (!net_->guidance_factors().empty()) {
    result.reason_names = run::guidance_names(net_);
    // The whole clip: the temporal MHSA attends across objects, so none is scored alone.
    attributions = guidance_ablation(heads_in, important, raw, result.reason_names, reasons);
  } else if (cue_reference_ && net_->has_box_features() && heads_in.box_features.defined()) {
    result.reason_names = baselines::cue_names();
    attributions = cue_shapley(heads_in.box_features[0].index_select(0, torch::tensor(important)), clip.yaw_rate_deg_s);
    for (const auto& a : attributions) reasons.push_back(baselines::top_cue(a));
  }
  for (size_t i = 0; i < attributions.size(); ++i) {
    ObjectScore& s = result.objects[static_cast<size_t>(important[i])];
    s.reason = reasons[i];
    for (double v : attributions[i].cues) s.contributions.push_back(static_cast<float>(v));
  }
  times_.reasons_ms = ms_since(t0);
}

std::vector<baselines::CueAttribution> StreamingEstimator::guidance_ablation(const model::HeadInputs& heads_in,
                                                                            const std::vector<int64_t>& slots,
                                                                            const std::vector<double>& raw,
                                                                            const std::vector<std::string>& names,
                                                                            std::vector<std::string>& reasons) {
  std::vector<std::vector<double>> without;  // [factor][object]
  {
    model::PrecisionScope precision(infer_.heads_precision);
    model::ImportanceNet& net = heads_net_.is_empty() ? net_ : heads_net_;
    model::HeadsPrecisionScope products(*net, heads_products());
    for (const auto& out : net->heads_without(heads_in, net->guidance_factors(), &parts_)) {
      const auto s = out.scores.to(torch::kDouble)[0].contiguous();
      without.emplace_back(s.data_ptr<double>(), s.data_ptr<double>() + s.size(0));
    }
  }
  std::vector<baselines::CueAttribution> out;
  std::vector<double> off(without.size());
  for (size_t i = 0; i < slots.size(); ++i) {
    for (size_t k = 0; k < without.size(); ++k) off[k] = without[k][static_cast<size_t>(slots[i])];
    reasons.emplace_back();
    out.push_back(run::guidance_attribution(raw[static_cast<size_t>(slots[i])], off, names, reasons.back()));
  }
  return out;
}

std::vector<baselines::CueAttribution> StreamingEstimator::cue_shapley(const torch::Tensor& box_features,
                                                                      double yaw_rate_deg_s) {
  if (!row_scorer_) row_scorer_ = run::network_row_scorer(net_, data_.clip_length);
  baselines::FeatureTable rows;
  rows.names = cue_reference_->feature_names;
  const torch::Tensor x = box_features.to(torch::kFloat).contiguous();  // [K, F]
  rows.x.assign(x.data_ptr<float>(), x.data_ptr<float>() + x.numel());
  rows.labels.assign(static_cast<size_t>(x.size(0)), 0);
  return baselines::cue_shapley(rows, std::vector<double>(rows.labels.size(), yaw_rate_deg_s), *cue_reference_,
                                row_scorer_);
}

model::LinearPrecision StreamingEstimator::heads_products() const {
  return infer_.heads_precision == "int8" ? model::LinearPrecision::kInt8 : model::LinearPrecision::kFp32;
}

void StreamingEstimator::smooth(FrameResult& result) {
  if (!smoother_) return;
  for (auto& o : result.objects) {
    o.score = static_cast<float>(smoother_->update(history_.id, o.track_id, result.frame, o.score));
    o.important = o.score >= threshold_;
  }
}

void StreamingEstimator::calibrate(FrameResult& result) {
  if (!calibration_) return;
  for (auto& o : result.objects) {
    o.score = static_cast<float>(calibration_->apply(o.score));
    o.important = o.score >= threshold_;
  }
}

void StreamingEstimator::validate(const StreamFrame& in, int frame) {
  if (in.rgb.empty() || in.rgb.type() != CV_8UC3)
    throw Error("StreamingEstimator::push: frame " + std::to_string(frame) + ": expected an RGB image (CV_8UC3)");
  if (frame == 0) {
    width_ = in.rgb.cols;
    height_ = in.rgb.rows;
  } else if (in.rgb.cols != width_ || in.rgb.rows != height_) {
    throw Error("StreamingEstimator::push: frame " + std::to_string(frame) + " is " +
                std::to_string(in.rgb.cols) + "x" + std::to_string(in.rgb.rows) + ", the stream's frames are " +
                std::to_string(width_) + "x" + std::to_string(height_));
  }
  for (size_t i = 1; i < in.objects.size(); ++i)
    for (size_t j = 0; j < i; ++j)
      if (in.objects[i].track_id == in.objects[j].track_id)
        throw Error("StreamingEstimator::push: frame " + std::to_string(frame) + ": track id " +
                    std::to_string(in.objects[i].track_id) + " appears twice (expected one box per track)");
  if (needs_semantic_ && in.semantic.empty() && !in.objects.empty())
    throw Error("StreamingEstimator::push: frame " + std::to_string(frame) +
                ": the model uses semantics (model.use_semantics) but no semantic image G was given");
}

const prep::FrameLanes& StreamingEstimator::frame_inputs(const StreamFrame& in) {
  const int S = prep_.input_size;
  if (!in.flow.empty() && (in.flow.rows != S || in.flow.cols != S || in.flow.type() != CV_8UC3))
    throw Error("StreamingEstimator::push: the given flow image must be [S, S] CV_8UC3 RGB");
  // V then M beside L, one thread each: all three are mostly single-threaded OpenCV work (at
  // paper size on KITTI frames: resize 1.7 ms, flow 2.6, lanes 3.1, which reads the full frame).
  // The resize ran alone before: OpenCV's second thread then waited for the CPU that OpenMP's
  // spinning worker held (1.7 ms, 0.9 without the spin). Each stage's time is its own thread's.
  const bool detect_lanes = !in.lanes;
  at::parallel_for(0, detect_lanes ? 2 : 1, 1, [&](int64_t begin, int64_t end) {
    for (int64_t job = begin; job < end; ++job) {
      auto start = Clock::now();
      if (job == 0) {
        last_v_ = prep::resize_frame(in.rgb, S);  // [S, S] RGB; the flow estimator reads it as it is
        times_.resize_ms = ms_since(start);
        start = Clock::now();
        cv::Mat flow = flow_->push(last_v_);  // keeps the estimator's previous frame in step
        last_m_ = in.flow.empty() ? flow : in.flow;
        times_.flow_ms = ms_since(start);
      } else {
        last_lanes_ = lanes_->detect(in.rgb);
        times_.lanes_ms = ms_since(start);
      }
    }
  });
  if (!detect_lanes) {
    last_lanes_ = *in.lanes;
    times_.lanes_ms = 0;
  }
  return last_lanes_;
}

StreamingEstimator::Slot StreamingEstimator::backbone_slot(const StreamFrame& in, int frame) {
  // One backbone after the other, each over both threads: side by side on one thread each they
  // took 23.1 ms against 21.3 (int8, paper size), and flow and lanes beside N_V and N_G gained
  // nothing either (both cores are busy in the convolutions).
  Slot slot;
  slot.frame = frame;
  if (!backbones_) return slot;
  const int S = prep_.input_size;
  auto t0 = Clock::now();
  slot.frame_map = net_->backbone_maps_rgb(model::BackboneKind::kFrame, rgb_bytes(last_v_))[0];  // [C, h, w]
  times_.frame_backbone_ms = ms_since(t0);
  if (flow_stream_) {
    t0 = Clock::now();
    slot.flow_map = net_->backbone_maps_rgb(model::BackboneKind::kFlow, rgb_bytes(last_m_))[0];
    times_.flow_backbone_ms = ms_since(t0);
  }
  if (needs_semantic_ && !in.objects.empty()) {
    if (in.semantic.rows != S || in.semantic.cols != S || in.semantic.type() != CV_8UC3)
      throw Error("StreamingEstimator::push: the semantic image must be [S, S] CV_8UC3 RGB");
    t0 = Clock::now();
    semantic_map_ = net_->backbone_maps_rgb(model::BackboneKind::kSemantic, rgb_bytes(in.semantic))[0];
    times_.semantic_backbone_ms = ms_since(t0);
  }
  return slot;
}

FrameResult StreamingEstimator::lane_result(int frame, const prep::FrameLanes& lanes) const {
  FrameResult result;
  result.frame = frame;
  for (const auto& poly : lanes.polylines) {
    data::Lane lane;
    for (const auto& p : poly) lane.points.emplace_back(p.x * width_, p.y * height_);
    result.lanes.push_back(std::move(lane));
  }
  return result;
}

std::optional<data::Clip> StreamingEstimator::clip_of(int frame, const StreamFrame& in, FrameResult& result) {
  const double beta = net_->config().beta;
  if (in.objects.empty()) {
    // No objects: nothing to score; the intention still follows the clip's E.
    result.yaw_rate_deg_s = history_.yaw_rate_deg_s[std::max(0, frame - data_.clip_length + 1)];
    result.intention = intention_of(result.yaw_rate_deg_s, beta);
    return std::nullopt;
  }
  const auto t0 = Clock::now();
  history_.image_width = width_;
  history_.image_height = height_;
  data::Clip clip = data::build_clip(history_, frame, data_);
  times_.clip_ms = ms_since(t0);
  result.yaw_rate_deg_s = clip.yaw_rate_deg_s;
  for (const auto& o : in.objects) {
    const bool kept = std::any_of(clip.objects.begin(), clip.objects.end(),
                                  [&](const data::ClipObject& c) { return c.obj_id == o.track_id; });
    if (!kept) result.skipped_tracks.push_back(o.track_id);
  }
  if (clip.objects.empty()) {
    result.intention = intention_of(clip.yaw_rate_deg_s, beta);
    return std::nullopt;
  }
  return clip;
}

model::HeadInputs StreamingEstimator::head_inputs(const data::Clip& clip, const prep::FrameLanes& lanes) {
  const auto t0 = Clock::now();
  const run::BatchBuilder builder(net_->config(), {history_}, nullptr);
  model::ClipBatch batch = builder.build({&clip}, run::InputNeeds{}).inputs;
  set_batch_lanes(batch, lanes);
  times_.clip_ms += ms_since(t0);
  model::HeadInputs heads_in;
  heads_in.boxes = batch.boxes.to(torch::kFloat);  // [1, N, T, 4]
  heads_in.valid = batch.valid.to(torch::kBool);   // [1, N]
  heads_in.lanes = batch.lanes;                    // [1, 4, 10, 2]
  heads_in.lane_valid = batch.lane_valid;          // [1, 4]
  heads_in.yaw_rate = batch.yaw_rate;              // [1]
  heads_in.speed = batch.speed;                    // [1] (0: the stream carries no speed)
  heads_in.future_yaw_rate = batch.future_yaw_rate;  // [1, K] (what the stream knows: the last E held)
  heads_in.future_speed = batch.future_speed;        // [1, K]
  heads_in.box_features = batch.box_features;        // [1, N, F] (model.box_features > 0, e.g. Ohn-Bar's attributes)
  return heads_in;
}

const StreamingEstimator::CachedRoi* StreamingEstimator::cached(int slot, const std::array<float, 4>& box) const {
  const auto& rois = ring_[slot].rois;
  auto it = std::find_if(rois.begin(), rois.end(), [&](const CachedRoi& c) { return c.box == box; });
  return it == rois.end() ? nullptr : &*it;
}

void StreamingEstimator::cache_rois(const data::Clip& clip, const torch::Tensor& boxes) {
  // Which (ring slot, box) pairs the clip needs and are not cached yet. boxes: [N, T, 4].
  const int T = data_.clip_length;
  const int64_t n = boxes.size(0);
  auto acc = boxes.accessor<float, 3>();
  std::vector<std::pair<int, int64_t>> missing;  // (slot, box row n*T+t) to compute
  const int first_frame = ring_.front().frame;
  for (int64_t o = 0; o < n; ++o)
    for (int t = 0; t < T; ++t) {
      const int s = clip.frames[t] - first_frame;
      if (s < 0 || s >= static_cast<int>(ring_.size()))
        throw Error("StreamingEstimator: internal: clip frame outside the ring buffer");
      const auto key = box_key(acc[o][t]);
      if (cached(s, key)) continue;
      const bool queued = std::any_of(missing.begin(), missing.end(), [&](const std::pair<int, int64_t>& m) {
        return m.first == s && box_key(acc[m.second / T][m.second % T]) == key;
      });
      if (!queued) missing.emplace_back(s, o * T + t);
    }
  if (missing.empty()) return;

  auto t0 = Clock::now();
  // The maps of the slots these boxes lie in (at a steady state the newest one only), stacked.
  std::vector<int64_t> slots;  // distinct ring slots, in first-use order
  std::vector<int64_t> slot_index, rows;
  for (const auto& [s, row] : missing) {
    auto it = std::find(slots.begin(), slots.end(), s);
    if (it == slots.end()) it = slots.insert(slots.end(), s);
    slot_index.push_back(it - slots.begin());
    rows.push_back(row);
  }
  std::vector<torch::Tensor> frame_maps, flow_maps;
  for (const int64_t s : slots) {
    frame_maps.push_back(ring_[static_cast<size_t>(s)].frame_map);
    if (flow_stream_) flow_maps.push_back(ring_[static_cast<size_t>(s)].flow_map);
  }
  const torch::Tensor fmaps = torch::stack(frame_maps);  // [slots, C, h, w]
  const torch::Tensor mmaps = flow_stream_ ? torch::stack(flow_maps) : torch::Tensor();
  const torch::Tensor map_index = torch::tensor(slot_index, torch::kLong);
  const torch::Tensor miss_boxes = boxes.view({n * T, 4}).index_select(0, torch::tensor(rows, torch::kLong));
  const torch::Tensor froi = net_->roi_features(fmaps, miss_boxes, map_index);  // [K, C, R, R]
  const torch::Tensor mroi = flow_stream_ ? net_->roi_features(mmaps, miss_boxes, map_index) : torch::Tensor();
  times_.roi_ms = ms_since(t0);
  torch::Tensor fproj, mproj;
  if (temporal_) {
    t0 = Clock::now();
    fproj = net_->lstm_input_projection(model::Stream::kFrame, froi.flatten(1));  // [K, 4H]
    if (flow_stream_) mproj = net_->lstm_input_projection(model::Stream::kFlow, mroi.flatten(1));
    times_.lstm_ms = ms_since(t0);
  }
  // Reduced-precision heads quantise the T-means of these features anyway: kept in bf16, they
  // halve what gather_features reads (the mean itself is summed in fp32).
  const auto roi_dtype = heads_products() == model::LinearPrecision::kFp32 ? torch::kFloat : torch::kBFloat16;
  for (size_t k = 0; k < missing.size(); ++k) {
    const auto [s, row] = missing[k];
    CachedRoi c;
    c.box = box_key(acc[row / T][row % T]);
    if (spatial_) {  // contiguous rows: gather_features reads them as plain arrays
      c.frame_roi = froi[k].to(roi_dtype).contiguous();
      if (flow_stream_) c.flow_roi = mroi[k].to(roi_dtype).contiguous();
    }
    if (temporal_) {
      c.frame_projection = fproj[k];
      if (flow_stream_) c.flow_projection = mproj[k];
    }
    ring_[s].rois.push_back(std::move(c));
  }
  times_.roi_computed = static_cast<int>(missing.size());
}

void StreamingEstimator::gather_features(const data::Clip& clip, model::HeadInputs& heads_in) {
  // The clip's [N, T, ...] from the cache: the ROI features averaged over T straight from the
  // cached rows (stacking N * T maps of C * R * R first costs ~100 ms at N = 10), the projections
  // stacked.
  const auto t0 = Clock::now();
  const int T = data_.clip_length;
  const torch::Tensor boxes = heads_in.boxes[0];  // [N, T, 4]
  const int64_t n = boxes.size(0);
  auto acc = boxes.accessor<float, 3>();
  const int first_frame = ring_.front().frame;
  std::vector<const CachedRoi*> entries;  // [N * T]
  for (int64_t o = 0; o < n; ++o)
    for (int t = 0; t < T; ++t) entries.push_back(cached(clip.frames[t] - first_frame, box_key(acc[o][t])));
  if (spatial_) {
    auto mean = [&](torch::Tensor CachedRoi::*field) {  // [1, N, C, R, R] fp32
      const torch::Tensor& first = entries.front()->*field;
      const auto dtype = first.scalar_type();
      std::vector<torch::Tensor> converted;  // rows cached in the other dtype (the heads' precision changed)
      std::vector<const void*> rows;
      for (const CachedRoi* c : entries) {
        const torch::Tensor& r = c->*field;
        if (r.scalar_type() != dtype) converted.push_back(r.to(dtype).contiguous());
        rows.push_back(r.scalar_type() == dtype ? r.data_ptr() : converted.back().data_ptr());
      }
      torch::Tensor out = torch::empty({n, first.size(0), first.size(1), first.size(2)});
      mean_over_t(rows, n, T, first.numel(), dtype == torch::kBFloat16 ? RowType::kBf16 : RowType::kFp32,
                  out.data_ptr<float>());
      return out.unsqueeze(0);
    };
    heads_in.frame_roi_mean = mean(&CachedRoi::frame_roi);
    if (flow_stream_) heads_in.flow_roi_mean = mean(&CachedRoi::flow_roi);
  }
  if (temporal_) {
    auto stacked = [&](torch::Tensor CachedRoi::*field) {  // [1, N, T, 4H]
      std::vector<torch::Tensor> parts;
      for (const CachedRoi* c : entries) parts.push_back(c->*field);
      return torch::stack(parts).view({1, n, T, parts.front().size(0)});  // fp32: lstm_input_projection returns fp32
    };
    heads_in.frame_projection = stacked(&CachedRoi::frame_projection);
    if (flow_stream_) heads_in.flow_projection = stacked(&CachedRoi::flow_projection);
  }
  if (disg_) heads_in.semantic_maps = (needs_semantic_ ? semantic_map_ : ring_.back().frame_map).unsqueeze(0);
  times_.gather_ms = ms_since(t0);
}

void StreamingEstimator::score_objects(const data::Clip& clip, const StreamFrame& in,
                                       const model::HeadInputs& heads_in, FrameResult& result) {
  const auto t0 = Clock::now();
  model::ModelOutput out;
  {
    model::PrecisionScope precision(infer_.heads_precision);
    const bool keep = infer_.reasons && !net_->guidance_factors().empty();  // the reasons' passes reuse them
    model::ImportanceNet& net = heads_net_.is_empty() ? net_ : heads_net_;
    model::HeadsPrecisionScope products(*net, heads_products());
    out = net->heads(heads_in, model::Guidance::kNone, keep ? &parts_ : nullptr);
  }
  times_.heads_ms = ms_since(t0);

  const auto scores = out.scores.to(torch::kFloat)[0];  // [N]
  const bool gate = out.gate_p.defined();
  result.intention = static_cast<int>(out.intention[0].item<int64_t>());
  const int64_t n = static_cast<int64_t>(clip.objects.size());
  for (int64_t o = 0; o < n; ++o) {
    const auto& co = clip.objects[o];
    ObjectScore s;
    s.track_id = co.obj_id;
    s.box = co.boxes.back();
    s.score = scores[o].item<float>();
    s.important = s.score >= threshold_;
    if (gate) {
      s.gate_p = out.gate_p.to(torch::kFloat)[0][o].item<float>();
      s.gate_pc = out.gate_pc.to(torch::kFloat)[0][o].item<float>();
    }
    for (const auto& b : in.objects)
      if (b.track_id == co.obj_id) s.label = b.label;
    result.objects.push_back(s);
  }
  times_.objects = static_cast<int>(n);
}

}  // namespace toi::infer
