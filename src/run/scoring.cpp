#include "run/scoring.h"

#include <algorithm>
#include <memory>

#include "core/error.h"
#include "core/progress.h"

namespace toi::run {

void append_scores(const TrainBatch& batch, const torch::Tensor& scores,
                   std::vector<eval::ScoredObject>& out) {
  const auto s = scores.detach().to(torch::kCPU).to(torch::kDouble).contiguous();
  auto a = s.accessor<double, 2>();
  for (size_t b = 0; b < batch.objects.size(); ++b)
    for (size_t n = 0; n < batch.objects[b].size(); ++n) {
      const ObjectRef& o = batch.objects[b][n];
      out.push_back({o.drive_id, o.frame, o.obj_id, o.label, a[b][n]});
    }
}

void for_each_batch(model::ImportanceNet& net, const BatchBuilder& builder, const std::vector<const data::Clip*>& clips,
                    BackboneMapCache* maps, const ScoringOptions& options,
                    const std::function<void(const TrainBatch& batch, const model::HeadInputs& inputs)>& each) {
  if (options.batch_size <= 0) throw Error("run::scoring", 0, "batch_size must be positive");
  net->eval();
  torch::NoGradGuard no_grad;
  const InputNeeds needs = input_needs(net);
  const torch::Device device = net->parameters().empty() ? torch::Device(torch::kCPU)
                                                         : net->parameters().front().device();
  std::unique_ptr<BackboneMapCache> own;
  if (!maps && (needs.frames || needs.semantic)) {
    own = std::make_unique<BackboneMapCache>(net, builder, BackboneCacheOptions{});
    maps = own.get();
  }
  ProgressBar bar(options.label, static_cast<int64_t>(clips.size()), "clips", options.progress);
  for (size_t start = 0; start < clips.size(); start += options.batch_size) {
    const size_t end = std::min(clips.size(), start + static_cast<size_t>(options.batch_size));
    const std::vector<const data::Clip*> part(clips.begin() + start, clips.begin() + end);
    TrainBatch batch = builder.build(part, InputNeeds{});
    if (maps) maps->fill(batch, part, needs);
    batch.to(device);
    each(batch, net->prepare(batch.inputs));
    bar.advance(static_cast<int64_t>(part.size()));
  }
  bar.finish();
}

std::vector<eval::ScoredObject> score_clips(model::ImportanceNet& net, const BatchBuilder& builder,
                                            const std::vector<const data::Clip*>& clips,
                                            BackboneMapCache* maps, const ScoringOptions& options) {
  std::vector<eval::ScoredObject> out;
  for_each_batch(net, builder, clips, maps, options, [&](const TrainBatch& batch, const model::HeadInputs& in) {
    append_scores(batch, net->heads(in).scores, out);
  });
  return out;
}

}  // namespace toi::run
