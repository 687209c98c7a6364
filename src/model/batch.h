#pragma once
// The model's input and output: a batch of B clips, each with N (padded) objects and T frames.
// Built by run/batch_builder from data::Clip + prepared inputs; also built by hand in tests.
#include <torch/torch.h>

namespace toi::model {

struct ClipBatch {
  // ---- images (absent in image_free mode, or when the *_maps below are given) ----
  torch::Tensor frames;    // V: [B, T, 3, S, S] float RGB in [0, 1], S = input_size
  torch::Tensor flows;     // M: [B, T, 3, S, S] float HSV-wheel flow image in [0, 1]
  torch::Tensor semantic;  // G: [B, 3, S, S] float palette colour image of the last frame, [0, 1]
  // ---- precomputed backbone maps (frozen mode / streaming): used instead of the images ----
  torch::Tensor frame_maps;     // [B, T, C, S/32, S/32]
  torch::Tensor flow_maps;      // [B, T, C, S/32, S/32]
  torch::Tensor semantic_maps;  // [B, C, S/32, S/32]
  // ---- objects ----
  torch::Tensor boxes;     // [B, N, T, 4] float x1y1x2y2 in input pixels (scaled to S x S)
  torch::Tensor valid;     // [B, N] bool: a real object (true) or padding (false)
  torch::Tensor box_features;  // [B, N, F] float hand features (model.box_features > 0; 0 at padding)
  // ---- top-down inputs ----
  torch::Tensor lanes;       // L: [B, 4, 10, 2] float lane points (x, y) / S in [0, 1]
  torch::Tensor lane_valid;  // [B, 4] bool: lane present
  torch::Tensor yaw_rate;    // E: [B] float deg/s (+ = turning left)
  // ---- ego motion for the Table 2 baselines (model/baselines; may stay undefined) ----
  torch::Tensor speed;            // [B] float m/s OXTS forward speed at the clip's last frame (0 without OXTS)
  torch::Tensor future_yaw_rate;  // [B, K] float deg/s at the K = model.future_frames frames after the clip
  torch::Tensor future_speed;     // [B, K] float m/s likewise (the drive's last record repeats past its end)
};

struct ModelOutput {
  torch::Tensor scores;      // [B, N] importance probability A[:, 1] in [0, 1]; 0 at padding
  torch::Tensor logits;      // [B, N, 2] pre-softmax OIE output (box_ensemble > 1: the log of
                             //   the members' mean probabilities)
  torch::Tensor member_logits;  // [K, B, N, 2] each member's OIE output (box_ensemble > 1 only)
  torch::Tensor gate_p;      // [B, N] TRG gate probability p (undefined when unused)
  torch::Tensor gate_pc;     // [B, N] p_c applied (1 or alpha; undefined when unused)
  torch::Tensor intention;   // [B] int64: +1 left (E > beta), -1 right (E < -beta), 0 straight
  torch::Tensor aux_loss;    // [] auxiliary loss of a baseline, weighted, added to the training loss
                             //   (Li, in training with the batch's future targets; else undefined)
};

}  // namespace toi::model
