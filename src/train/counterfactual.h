#pragma once
// Counterfactual supervision of the guidance factors (train.counterfactual_weight; docs/reasons.md,
// "Factors trained to mean what they say").
//
// A reason of the paper's network is the guidance factor whose removal lowers the score most
// (run/explain.h). Trained on the labels alone, nothing asks a factor's removal to mean anything:
// switching DISG's intention off changes many scores at once. On a set `toi synth` made, each
// object's rule side file says what its label would have been in a world changed in one fact.
// This loss asks the pass with a factor switched off (ImportanceNet::heads_without) to give that
// world's label:
//
//   factor off      world (data::Counterfactual)       target
//   intention       the ego goes straight               the `straight` column
//   semantic        the person is on the sidewalk       the `sidewalk` column
//   traffic_rule    a solid line beside every oncomer   0 for every case the traffic rule decides
//
// and, for every other object, the full pass's own score: a factor's removal must change only
// its rule's cases. Objects of drives without a side file (e.g. Ohn-Bar's, data.sources) are not
// supervised.
#include <map>
#include <string>
#include <vector>

#include "data/rule_labels.h"
#include "data/types.h"
#include "model/importance_net.h"
#include "run/batch_builder.h"

namespace toi::train {

// The world whose label the pass without `factor` is asked for.
data::Counterfactual counterfactual_of(model::Guidance factor);

class CounterfactualTargets {
 public:
  // The side files of the scored drives (DIR/annotations/rules beside each drive's annotation
  // folder). Throws toi::Error naming the folder when no scored drive has one (the weight needs
  // a set toi synth made), and as data::read_rule_rows on a malformed file.
  explicit CounterfactualTargets(const std::vector<data::Drive>& drives);

  // labels [B, N] float (the world's labels; 0 at padding), changed [B, N] float (1 where the
  // world's label differs from the object's) and supervised [B, N] float (1 where the object has
  // a rule row). Throws toi::Error naming the side file when a drive with one has
  // no row for an object of the batch.
  struct Targets {
    torch::Tensor labels, changed, supervised;
  };
  Targets of(const run::TrainBatch& batch, model::Guidance factor) const;

  size_t drives() const { return rows_.size(); }

 private:
  std::map<std::string, data::RuleRows> rows_;  // drive id -> its side file
  std::map<std::string, std::string> files_;    // drive id -> the side file's path
};

// weight x the mean over `factors` of each pass without a factor (`without[k]`, logits
// [B, N, 2]) against its targets: BCE towards the counterfactual label where the factor's world
// changes it, else towards the full pass's own score (`full`, not differentiated through: its
// removal should change nothing there), over the supervised objects (sample weights kept;
// `normaliser` as importance_loss).
torch::Tensor counterfactual_loss(const model::ModelOutput& full, const std::vector<model::ModelOutput>& without,
                                  const std::vector<model::Guidance>& factors, const run::TrainBatch& batch,
                                  const CounterfactualTargets& targets, double weight, int64_t normaliser);

}  // namespace toi::train
