#pragma once
// The training loss of the paper: BCE(score, label) + focal loss (gamma 2, alpha 0.25), both
// averaged over the real (valid) objects of a batch; padding never contributes.
//
// The score is p = Softmax(logits)[1] (the OIE output A[:, 1]); both terms are computed from
// log-probabilities (log_softmax of the two logits), which is exact and stays finite where
// p saturates, instead of log(p) of a rounded probability.
//   BCE   = -[y log p + (1 - y) log(1 - p)]
//   focal = -alpha_t (1 - p_t)^gamma log p_t,  p_t = p if y = 1 else 1 - p,
//           alpha_t = alpha if y = 1 else 1 - alpha   (Lin et al.; torchvision convention)
#include <torch/torch.h>

namespace toi::train {

struct LossTerms {
  torch::Tensor total;  // [] bce + focal
  torch::Tensor bce;    // [] mean over valid objects
  torch::Tensor focal;  // [] mean over valid objects
  int64_t objects = 0;  // valid objects averaged over
};

// logits: [B, N, 2] OIE pre-softmax outputs; labels: [B, N] (any dtype, 0/1); valid: [B, N] bool.
// With no valid object the terms are 0 (and carry a zero gradient). `normaliser` > 0 averages
// over that many objects instead of the batch's own (a data-parallel rank passes the global
// batch's count, so that the ranks' losses sum to the global batch's mean). `weights` [B, N]
// (when defined): each object's terms times its sample weight (data.sources' weight), still
// divided by the object count, so that weight 1 everywhere is the unweighted loss.
LossTerms importance_loss(const torch::Tensor& logits, const torch::Tensor& labels,
                          const torch::Tensor& valid, double focal_gamma, double focal_alpha,
                          int64_t normaliser = 0, const torch::Tensor& weights = {});

// Elementwise terms, for tests and diagnostics: [B, N] each, padding included.
torch::Tensor bce_terms(const torch::Tensor& logits, const torch::Tensor& labels);
torch::Tensor focal_terms(const torch::Tensor& logits, const torch::Tensor& labels, double gamma,
                          double alpha);

}  // namespace toi::train
