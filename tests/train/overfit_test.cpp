// The tiny model (every part of the paper's network, with backbones) drives the loss of two
// clips near zero with the trainer's optimiser and loss: gradients reach every stage.
#include <gtest/gtest.h>

#include "model/importance_net.h"
#include "run/batch_builder.h"
#include "train/loss.h"
#include "train_fixtures.h"

namespace toi::train {
namespace {

data::Clip make_clip(const std::string& drive, int end, const std::vector<int>& labels) {
  data::Clip c;
  c.drive_id = drive;
  c.end_frame = end;
  for (int t = 0; t < 4; ++t) c.frames.push_back(end - 3 + t);
  c.yaw_rate_deg_s = drive == "0001" ? 3.0 : -0.5;
  for (size_t j = 0; j < labels.size(); ++j) {
    data::ClipObject o;
    o.obj_id = static_cast<int>(j) + 1;
    o.label = labels[j];
    for (int t = 0; t < 4; ++t) {
      const float x = 100.0f + 300.0f * j + 5.0f * t;
      o.boxes.push_back({x, 120.0f + 10.0f * j, x + 150.0f, 300.0f});
      o.observed.push_back(true);
    }
    c.objects.push_back(o);
  }
  return c;
}

TEST(Overfit, TinyModelDrivesTwoClipsLossNearZero) {
  at::set_num_threads(2);
  torch::manual_seed(0);
  const ExperimentConfig config = test::tiny_image_config();
  model::ImportanceNet net(config.model);
  data::Drive d1, d2;
  d1.id = "0001";
  d2.id = "0002";
  const data::Clip a = make_clip("0001", 10, {1, 0, 0}), b = make_clip("0002", 20, {0, 1});
  run::BatchBuilder builder(config.model, {d1, d2}, nullptr);
  run::TrainBatch batch = builder.build({&a, &b}, run::InputNeeds{});
  const int64_t s = config.model.input_size;
  batch.inputs.frames = torch::rand({2, 4, 3, s, s});
  batch.inputs.flows = torch::rand({2, 4, 3, s, s});
  batch.inputs.semantic = torch::rand({2, 3, s, s});
  batch.inputs.lanes = torch::rand({2, 4, 10, 2});
  batch.inputs.lane_valid = torch::ones({2, 4}, torch::kBool);

  torch::optim::SGD optimizer(net->parameters(),
                              torch::optim::SGDOptions(0.05).momentum(0.9).weight_decay(5e-4));
  net->train();
  double first = 0, last = 0;
  for (int step = 0; step < 150; ++step) {
    const auto out = net->forward(batch.inputs);
    const auto loss = importance_loss(out.logits, batch.labels, batch.inputs.valid, 2.0, 0.25);
    if (step == 0) first = loss.total.item<double>();
    last = loss.total.item<double>();
    optimizer.zero_grad();
    loss.total.backward();
    optimizer.step();
    if (last < 0.01) break;
  }
  EXPECT_GT(first, 0.3);
  EXPECT_LT(last, 0.02) << "loss went from " << first << " to " << last;
  // The scores separate the labels (same mode as trained: BatchNorm on batch statistics).
  torch::NoGradGuard no_grad;
  const auto scores = net->forward(batch.inputs).scores;
  EXPECT_GT(scores[0][0].item<float>(), 0.9f);
  EXPECT_LT(scores[0][1].item<float>(), 0.1f);
  EXPECT_GT(scores[1][1].item<float>(), 0.9f);
}

}  // namespace
}  // namespace toi::train
