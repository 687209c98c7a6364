#pragma once
// data::Clip + prepared inputs (prep cache) -> model::ClipBatch, with the labels and the identity
// of every object so that scores can be attached back to them.
//
// Boxes are scaled with the frames (x by S / width, y by S / height of the drive's original
// frames) and objects are padded to the batch's largest N with valid = false. Without a cache
// (image-free runs) lanes are zeros with lane_valid = false; E is the clip's yaw rate (0 when the
// drive has no OXTS). With model.box_features = F > 0 every object also gets the F hand features
// of src/baselines' "box" set (at its default settings).
#include <torch/torch.h>

#include <map>
#include <string>
#include <vector>

#include "baselines/config.h"
#include "data/types.h"
#include "model/batch.h"
#include "model/config.h"
#include "model/importance_net.h"

namespace cv {
class Mat;
}

namespace toi::prep {
class PreparedCache;
}

namespace toi::run {

// [H, W] CV_8UC3 RGB -> [3, H, W] float in [0, 1], contiguous, in one pass over both threads: the
// images every backbone reads, in training and in a stream. Equal to the bit to LibTorch's
// permute + to(float) + div(255), which took 0.22 ms at 320 x 320 (tested).
torch::Tensor rgb_to_chw_float(const cv::Mat& rgb);

// The identity of one real object of a batch.
struct ObjectRef {
  std::string drive_id;
  int frame = 0;   // the clip's end frame (the annotated frame)
  int obj_id = 0;
  int label = 0;
};

struct TrainBatch {
  model::ClipBatch inputs;
  torch::Tensor labels;                         // [B, N] float 0/1, 0 at padding
  torch::Tensor weights;                        // [B, N] float sample weight (the clip's), 0 at padding
  std::vector<std::vector<ObjectRef>> objects;  // [B][n_b]: the real objects in slot order
  int64_t num_objects() const;                  // real objects in the batch
  void to(torch::Device device);                // moves every tensor (a no-op where it already is)
};

// Which inputs a model reads (its backbones decide): images of V and M, G, lanes.
struct InputNeeds {
  bool frames = false;    // V (frame backbone), and M with `flows`
  bool flows = true;      // M as well as V (false: a model without a flow backbone)
  bool semantic = false;  // G (semantic backbone)
};
InputNeeds input_needs(const model::ImportanceNet& net);

class BatchBuilder {
 public:
  // drives: every drive clips may come from (their original frame sizes); cache: prepared
  // inputs, or nullptr (image-free: no images, lanes zeros). The cache's input size must equal
  // config.input_size (toi::Error otherwise).
  BatchBuilder(const model::ModelConfig& config, const std::vector<data::Drive>& drives,
               const prep::PreparedCache* cache);

  // Boxes, validity, lanes, E and labels of `clips`; images as well when `images` is set
  // (frames, flows: [B, T, 3, S, S]; semantic: [B, 3, S, S] when needs.semantic).
  TrainBatch build(const std::vector<const data::Clip*>& clips, const InputNeeds& images) const;

  // One image from the cache: [3, S, S] float in [0, 1]. kind: frame (V), flow (M) or semantic (G).
  torch::Tensor image(const std::string& drive_id, int frame, model::BackboneKind kind) const;

  bool has_cache() const { return cache_ != nullptr; }
  int input_size() const { return input_size_; }

 private:
  struct FrameSize {
    int width = 0, height = 0;
  };
  const FrameSize& frame_size(const std::string& drive_id) const;

  // [B, N, F] hand features of the clips' objects (baselines "box" set), 0 at padding.
  torch::Tensor box_features(const std::vector<const data::Clip*>& clips, int64_t n) const;

  int input_size_ = 320;
  int lanes_ = 4, lane_points_ = 10;
  int box_features_ = 0;  // F (model.box_features)
  baselines::BaselineConfig box_options_;  // the "box" set of F columns (box_set_of_width)
  int future_frames_ = 10;  // K (model.future_frames)
  // Per drive, per frame OXTS yaw rate (deg/s) and forward speed (m/s); empty without OXTS.
  std::map<std::string, std::pair<std::vector<double>, std::vector<double>>> ego_;
  std::map<std::string, FrameSize> sizes_;
  const prep::PreparedCache* cache_ = nullptr;
};

}  // namespace toi::run
