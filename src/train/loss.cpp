#include "train/loss.h"

#include "core/error.h"

namespace toi::train {
namespace {

void check_shapes(const torch::Tensor& logits, const torch::Tensor& labels) {
  if (logits.dim() != 3 || logits.size(2) != 2)
    throw Error("train::loss", 0, "logits must be [B, N, 2], got " + std::to_string(logits.dim()) +
                                      " dimensions");
  if (labels.dim() != 2 || labels.size(0) != logits.size(0) || labels.size(1) != logits.size(1))
    throw Error("train::loss", 0, "labels must be [B, N] matching the logits");
}

}  // namespace

torch::Tensor bce_terms(const torch::Tensor& logits, const torch::Tensor& labels) {
  check_shapes(logits, labels);
  const auto logp = torch::log_softmax(logits, /*dim=*/-1);
  const auto y = labels.to(logits.scalar_type());
  return -(y * logp.select(-1, 1) + (1 - y) * logp.select(-1, 0));
}

torch::Tensor focal_terms(const torch::Tensor& logits, const torch::Tensor& labels, double gamma,
                          double alpha) {
  check_shapes(logits, labels);
  const auto logp = torch::log_softmax(logits, /*dim=*/-1);
  const auto y = labels.to(logits.scalar_type());
  // log p_t = log p where y = 1, log(1 - p) where y = 0 (labels are 0/1, so a blend is exact).
  const auto log_pt = y * logp.select(-1, 1) + (1 - y) * logp.select(-1, 0);
  const auto alpha_t = y * alpha + (1 - y) * (1 - alpha);
  const auto one_minus_pt = (1 - log_pt.exp()).clamp_min(0);
  return -alpha_t * one_minus_pt.pow(gamma) * log_pt;
}

LossTerms importance_loss(const torch::Tensor& logits, const torch::Tensor& labels,
                          const torch::Tensor& valid, double focal_gamma, double focal_alpha,
                          int64_t normaliser, const torch::Tensor& weights) {
  if (valid.sizes() != labels.sizes())
    throw Error("train::loss", 0, "valid must be [B, N] matching the labels");
  if (weights.defined() && weights.sizes() != labels.sizes())
    throw Error("train::loss", 0, "weights must be [B, N] matching the labels");
  const auto mask = valid.to(torch::kBool);
  const auto zero = torch::zeros({}, logits.options());
  LossTerms out;
  out.objects = mask.sum().item<int64_t>();
  const auto denom = normaliser > 0 ? normaliser : std::max<int64_t>(out.objects, 1);
  // Padded logits are replaced by zeros before any arithmetic, and padded terms selected away:
  // padding contributes exactly 0 and gets a zero gradient, even when the model leaves garbage
  // (inf, NaN) there.
  const auto safe = torch::where(mask.unsqueeze(-1), logits, zero);
  auto weighted = [&](const torch::Tensor& terms) {
    const auto kept = torch::where(mask, terms, zero);
    return (weights.defined() ? kept * weights.to(kept.scalar_type()) : kept).sum() / double(denom);
  };
  out.bce = weighted(bce_terms(safe, labels));
  out.focal = weighted(focal_terms(safe, labels, focal_gamma, focal_alpha));
  out.total = out.bce + out.focal;
  return out;
}

}  // namespace toi::train
