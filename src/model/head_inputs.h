#pragma once
// What the per-clip part of a network reads: the per-object results of the per-frame stages
// (backbone maps -> ROI features -> LSTM input projections) + the clip inputs. Shared by
// ImportanceNet::heads() and the Table 2 baselines (model/baselines/).
#include <torch/torch.h>

namespace toi::model {

// Fields of a path that the config switches off may stay undefined.
struct HeadInputs {
  torch::Tensor frame_roi_mean;   // [B, N, C, R, R] mean over T of ROI features of V   (use_spatial)
  torch::Tensor flow_roi_mean;    // [B, N, C, R, R] mean over T of ROI features of M   (use_spatial)
  torch::Tensor frame_projection; // [B, N, T, 4H] layer-1 input projection, V stream  (use_temporal)
  torch::Tensor flow_projection;  // [B, N, T, 4H] layer-1 input projection, M stream  (use_temporal)
  torch::Tensor semantic_maps;    // [B, C, h, w] N_G(G); the last frame's N_V map when
                                  //   use_semantics=false, and for the baselines' scene node (use_disg)
  torch::Tensor boxes;            // [B, N, T, 4] x1y1x2y2 input pixels
  torch::Tensor box_features;     // [B, N, F] hand features                          (box_features > 0)
  torch::Tensor valid;            // [B, N] bool
  torch::Tensor lanes;            // [B, lanes, lane_points, 2] (x, y) / S
  torch::Tensor lane_valid;       // [B, lanes] bool
  torch::Tensor yaw_rate;         // [B] deg/s
  torch::Tensor speed;            // [B] m/s ego forward speed (baselines; may be undefined = 0)
  torch::Tensor future_yaw_rate;  // [B, K] deg/s after the clip (baselines; may be undefined)
  torch::Tensor future_speed;     // [B, K] m/s after the clip (baselines; may be undefined)
};

}  // namespace toi::model
