#pragma once
// StreamingEstimator: importance of every object of a live stream, one frame at a time, equal to
// the from-scratch clip model (ImportanceNet::forward on the clip data::build_clip makes for
// that frame) but without recomputing the clip: a new frame costs one backbone pass per stream
// (frame V, flow M, semantic G) plus the per-object heads.
//
// State, for the last T frames (T = data.clip_length):
//   ring buffer   per frame: N_V(V) and N_M(M) maps [C, h, w]
//   ROI cache     per frame and box: ROI features [C, R, R] of both streams and their LSTM
//                 layer-1 input projections [4H] (computed once; lazily from the ring buffer for
//                 a track that appears after the frame, which holds its nearest box in time)
//   newest frame  N_G(G) map [C, h, w]
//   track history the boxes data::build_clip needs to hold a track's nearest box in time
// Clip rules are exactly data::build_clip's (it is called on the history): frames before the
// stream's start repeat frame 0, E is the yaw rate at the clip's first frame, degenerate boxes
// follow data.degenerate. Boxes, lanes and E become tensors through train's batch builder, so
// both paths see bit-identical inputs.
#include <torch/torch.h>
#include <opencv2/core.hpp>

#include <deque>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "data/config.h"
#include "baselines/cues.h"
#include "data/types.h"
#include "eval/score_calibration.h"
#include "infer/boxes_file.h"
#include "infer/config.h"
#include "infer/prediction.h"
#include "model/importance_net.h"
#include "prep/cache.h"
#include "prep/config.h"

namespace toi::prep {
class FlowEstimator;
class LaneDetector;
}  // namespace toi::prep

namespace toi::eval {
class TrackScoreSmoother;
}  // namespace toi::eval

namespace toi::infer {

// One frame of the stream.
struct StreamFrame {
  cv::Mat rgb;                       // [H, W] CV_8UC3 RGB at the original size (same every frame)
  std::vector<TrackedBox> objects;   // boxes in original pixels; track ids unique in the frame
  double yaw_rate_deg_s = 0;         // ego yaw rate at this frame, deg/s (+ = turning left)
  // Optional inputs computed elsewhere (else the estimator computes them):
  cv::Mat flow;                      // M: [S, S] CV_8UC3 RGB flow image previous -> this frame
  std::optional<prep::FrameLanes> lanes;  // L of this frame (else prep's lane detector)
  cv::Mat semantic;                  // G: [S, S] CV_8UC3 RGB palette image; required when the
                                     // model uses semantics (model.use_semantics and DISG)
};

class StreamingEstimator {
 public:
  // net: the model (put in eval mode; not trained further). data: clip length and degenerate
  // policy; prep: input size, flow method, lane detector; infer: precision of the heads.
  StreamingEstimator(model::ImportanceNet net, const data::DataConfig& data, const prep::PrepConfig& prep,
                     const InferConfig& infer);
  ~StreamingEstimator();
  StreamingEstimator(const StreamingEstimator&) = delete;
  StreamingEstimator& operator=(const StreamingEstimator&) = delete;

  // Pushes the next frame (frame index = frames pushed so far) and scores its objects; with
  // model.smooth > 0, each track's score is smoothed over its own past (eval/smoothing.h), as
  // batch scoring does, then mapped by the calibration when one is set.
  // Throws toi::Error on a frame of another size than the first, a non-RGB image, a track id
  // used twice, a missing semantic image the model needs.
  FrameResult push(const StreamFrame& frame);

  // Forgets everything: the next push is frame 0 of a new stream.
  void reset();

  const StageTimes& last_times() const { return times_; }
  int frames_pushed() const { return next_frame_; }
  // The V, M images of the last pushed frame ([S, S] CV_8UC3 RGB), e.g. to check or draw.
  const cv::Mat& last_frame_image() const { return last_v_; }
  const cv::Mat& last_flow_image() const { return last_m_; }
  const prep::FrameLanes& last_lanes() const { return last_lanes_; }
  // The cached state: (frame, box) ROI features held in the ring buffer, and the tracks whose
  // boxes the history still holds (a track that ended leaves both within T frames, and is
  // computed afresh when it returns).
  size_t cached_rois() const;
  size_t tracks_held() const;
  // Whether the model needs a semantic image G per frame.
  bool needs_semantic() const { return needs_semantic_; }
  // Reasons of an image-free network on box features (cue_shapley, run/explain.h) read this
  // reference (RUN/cue_reference.json); a network with guidance needs none. infer.reasons=false:
  // no reasons at all.
  void set_cue_reference(baselines::CueReference reference) { cue_reference_ = std::move(reference); }
  // The run's score calibration (eval.calibration; infer/run.h opens it): each pushed score,
  // after model.smooth, is mapped by it, and `important` follows the calibrated score. The
  // reasons still explain the model's own score.
  void set_calibration(eval::ScoreCalibration calibration) { calibration_ = std::move(calibration); }
  // An object is `important` when its (smoothed, calibrated) score >= threshold: eval.threshold
  // (make_estimator sets it from the run's config; 0.5 until set).
  void set_threshold(double threshold) { threshold_ = static_cast<float>(threshold); }

 private:
  struct CachedRoi {
    std::array<float, 4> box;                    // input pixels, as in the batch
    torch::Tensor frame_roi, flow_roi;           // [C, R, R] (spatial path): fp32, or bf16 under reduced-precision heads
    torch::Tensor frame_projection, flow_projection;  // [4H] (temporal path)
  };
  struct Slot {
    int frame = 0;
    torch::Tensor frame_map, flow_map;  // [C, h, w]
    std::vector<CachedRoi> rois;
  };

  // The stages of push(), in order.
  void validate(const StreamFrame& in, int frame);            // size, track ids, G given
  const prep::FrameLanes& frame_inputs(const StreamFrame& in);  // V, M [S, S] RGB; L
  Slot backbone_slot(const StreamFrame& in, int frame);       // N_V, N_M [C, h, w]; N_G
  void update_history(int frame, const std::vector<TrackedBox>& objects, double yaw_rate);
  FrameResult lane_result(int frame, const prep::FrameLanes& lanes) const;  // lanes in pixels
  // The clip of `frame` as data::build_clip makes it; nullopt when there is nothing to score
  // (then result holds E and the intention).
  std::optional<data::Clip> clip_of(int frame, const StreamFrame& in, FrameResult& result);
  model::HeadInputs head_inputs(const data::Clip& clip, const prep::FrameLanes& lanes);  // boxes, L, E
  const CachedRoi* cached(int slot, const std::array<float, 4>& box) const;  // null when absent
  void cache_rois(const data::Clip& clip, const torch::Tensor& boxes);  // ROI + projections of
                                                                        // the boxes [N, T, 4] not cached
  void gather_features(const data::Clip& clip, model::HeadInputs& heads_in);  // T-means, [1, N, T, 4H]
  void score_objects(const data::Clip& clip, const StreamFrame& in, const model::HeadInputs& heads_in,
                     FrameResult& result);  // heads -> scores, gate

  // infer.reasons: each object scored important (after smoothing) gets its reason and the
  // contributions to its raw score (before smoothing); the others get none.
  void explain_objects(const data::Clip& clip, const model::HeadInputs& heads_in, const std::vector<double>& raw,
                       FrameResult& result);
  // guidance_ablation of the objects at `slots` (heads() of the whole clip with each factor off) /
  // cue_shapley of box-feature rows [K, F] (run/explain.h).
  std::vector<baselines::CueAttribution> guidance_ablation(const model::HeadInputs& heads_in,
                                                          const std::vector<int64_t>& slots,
                                                          const std::vector<double>& raw,
                                                          const std::vector<std::string>& names,
                                                          std::vector<std::string>& reasons);
  std::vector<baselines::CueAttribution> cue_shapley(const torch::Tensor& box_features, double yaw_rate_deg_s);
  // The heads' large products (infer.heads_precision int8), set on the net for each heads pass.
  model::LinearPrecision heads_products() const;
  void smooth(FrameResult& result);  // model.smooth over each track's past
  void calibrate(FrameResult& result);  // the run's score calibration, when set

  model::ImportanceNet net_;
  float threshold_ = 0.5f;  // set_threshold
  std::unique_ptr<eval::TrackScoreSmoother> smoother_;  // null when model.smooth = 0
  model::ImportanceNet heads_net_{nullptr};  // bf16 copy of net_ for heads() (infer.heads_precision=bf16)
  data::DataConfig data_;
  prep::PrepConfig prep_;
  InferConfig infer_;
  bool spatial_ = false, temporal_ = false, disg_ = false, needs_semantic_ = false, backbones_ = false;
  bool flow_stream_ = false;  // the net reads M (N_M maps); false for the RGB-only baselines
  std::unique_ptr<prep::FlowEstimator> flow_;
  std::unique_ptr<prep::LaneDetector> lanes_;

  int next_frame_ = 0;
  int width_ = 0, height_ = 0;
  std::deque<Slot> ring_;          // frames max(0, t - T + 1) .. t
  torch::Tensor semantic_map_;     // [C, h, w] of the newest frame
  data::Drive history_;            // rows kept for build_clip (pruned), yaw rates of every frame
  cv::Mat last_v_, last_m_;
  prep::FrameLanes last_lanes_;
  StageTimes times_;
  std::optional<baselines::CueReference> cue_reference_;
  std::optional<eval::ScoreCalibration> calibration_;
  baselines::RowScorer row_scorer_;  // the net on box-feature rows (box networks with a reference)
  model::ImportanceNetImpl::HeadParts parts_;  // the last heads() pass's, for the guidance passes
};


// Sets batch.lanes [1, 4, 10, 2] and batch.lane_valid [1, 4] from L (the cache's layout, which
// train's batch builder copies the same way).
void set_batch_lanes(model::ClipBatch& batch, const prep::FrameLanes& lanes);

}  // namespace toi::infer
