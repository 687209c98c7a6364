#pragma once
// Goal (Gao, Tawari, Martin, ICRA 2019; docs/baselines.md "Goal"). Per object: an LSTM over the
// T frames of its ROI features in V and one in M (the shared backbones and ROI pooling, the
// shared LSTM code with its cached layer-1 input projection), plus its box trajectory (the
// shared GeometryEncoder) -> object feature [H]. The ego car's goal: its speed and yaw rate now
// and over the next K = model.future_frames frames (OXTS) -> MLP -> [G = model.goal_hidden].
// [object; goal] -> MLP(H + G -> oie_hidden -> 2). image_free: the object feature is the box
// trajectory alone.
#include "model/baselines/baseline_head.h"
#include "model/estimation.h"

namespace toi::model {

class GoalHeadImpl : public BaselineHeadImpl {
 public:
  GoalHeadImpl(const ModelConfig& config, int64_t channels);
  ModelOutput forward(const HeadInputs& in, const torch::Tensor& box_embedding) override;
  Lstm lstm(int stream) const override { return stream == 0 ? frame_lstm_ : flow_lstm_; }

 private:
  bool images_;
  int64_t k_;
  Lstm frame_lstm_{nullptr}, flow_lstm_{nullptr};  // LSTM(C*R*R, H, 1) over V and M ROI features
  GeometryEncoder geometry_{nullptr};              // boxes [B, N, T, 4] -> [B, N, H]
  torch::nn::Linear object_{nullptr};              // Linear(3H, H): [LSTM_V; LSTM_M; geometry]
  torch::nn::LayerNorm object_norm_{nullptr};
  torch::nn::Sequential goal_{nullptr};            // Linear(2 + 2K, G) ReLU Linear(G, G) ReLU
  torch::nn::Sequential head_{nullptr};            // Linear(H + G, oie_hidden) ReLU Linear(., 2)
};

}  // namespace toi::model
