// BCE + focal loss against hand-computed values, masking of padded objects, and a
// finite-difference check of the focal loss gradient.
#include "train/loss.h"

#include <gtest/gtest.h>

#include <cmath>

#include "core/error.h"

namespace toi::train {
namespace {

// Logits [1, n, 2] = (0, z): p = Softmax[1] = sigmoid(z).
torch::Tensor logits_for(const std::vector<double>& z) {
  auto t = torch::zeros({1, static_cast<int64_t>(z.size()), 2}, torch::kFloat64);
  for (size_t i = 0; i < z.size(); ++i) t[0][i][1] = z[i];
  return t;
}
torch::Tensor labels_of(const std::vector<double>& y) {
  return torch::tensor(y, torch::kFloat64).unsqueeze(0);
}
double sigmoid(double z) { return 1.0 / (1.0 + std::exp(-z)); }

TEST(Loss, BceByHand) {
  // p = sigmoid(0) = 0.5 with y = 1: -log 0.5; p = sigmoid(ln 3) = 0.75 with y = 0: -log 0.25.
  const auto terms = bce_terms(logits_for({0.0, std::log(3.0)}), labels_of({1, 0}));
  EXPECT_NEAR(terms[0][0].item<double>(), std::log(2.0), 1e-12);
  EXPECT_NEAR(terms[0][1].item<double>(), std::log(4.0), 1e-12);
}

TEST(Loss, FocalByHand) {
  // y = 1, p = 0.75: alpha (1 - 0.75)^2 (-log 0.75) = 0.25 * 0.0625 * 0.287682...
  // y = 0, p = 0.75: (1 - alpha) (0.75)^2 (-log 0.25) = 0.75 * 0.5625 * 1.386294...
  const auto terms =
      focal_terms(logits_for({std::log(3.0), std::log(3.0)}), labels_of({1, 0}), 2.0, 0.25);
  EXPECT_NEAR(terms[0][0].item<double>(), 0.25 * 0.0625 * -std::log(0.75), 1e-12);
  EXPECT_NEAR(terms[0][1].item<double>(), 0.75 * 0.5625 * -std::log(0.25), 1e-12);
  // gamma = 0 reduces focal to alpha-weighted BCE.
  const auto g0 = focal_terms(logits_for({0.3}), labels_of({1}), 0.0, 0.25);
  EXPECT_NEAR(g0[0][0].item<double>(), 0.25 * -std::log(sigmoid(0.3)), 1e-12);
}

TEST(Loss, MeanOverValidObjectsOnly) {
  // Three objects, the last one padding with an infinite logit: it must not count or poison.
  auto logits = logits_for({0.0, std::log(3.0), 0.0});
  logits[0][2][1] = std::numeric_limits<double>::infinity();
  logits.requires_grad_(true);
  const auto labels = labels_of({1, 0, 1});
  const auto valid = torch::tensor({true, true, false}).unsqueeze(0);
  const auto loss = importance_loss(logits, labels, valid, 2.0, 0.25);
  EXPECT_EQ(loss.objects, 2);
  const double bce = (std::log(2.0) + std::log(4.0)) / 2.0;
  const double focal =
      (0.25 * 0.25 * std::log(2.0) + 0.75 * 0.5625 * std::log(4.0)) / 2.0;
  EXPECT_NEAR(loss.bce.item<double>(), bce, 1e-12);
  EXPECT_NEAR(loss.focal.item<double>(), focal, 1e-12);
  EXPECT_NEAR(loss.total.item<double>(), bce + focal, 1e-12);
  loss.total.backward();
  const auto grad = logits.grad();
  EXPECT_TRUE(torch::isfinite(grad).all().item<bool>());
  EXPECT_EQ(grad[0][2].abs().sum().item<double>(), 0.0);
  EXPECT_GT(grad[0][0].abs().sum().item<double>(), 0.0);
}

// Sample weights scale each object's terms; the divisor stays the object count, so weights of 1
// are the unweighted loss.
TEST(Loss, SampleWeightsScaleTermsNotTheCount) {
  const auto logits = logits_for({0.0, std::log(3.0)});
  const auto labels = labels_of({1, 0});
  const auto valid = torch::tensor({true, true}).unsqueeze(0);
  const auto plain = importance_loss(logits, labels, valid, 2.0, 0.25);
  const auto ones = importance_loss(logits, labels, valid, 2.0, 0.25, 0, torch::ones({1, 2}));
  EXPECT_NEAR(ones.total.item<double>(), plain.total.item<double>(), 1e-12);
  const auto w = importance_loss(logits, labels, valid, 2.0, 0.25, 0, torch::tensor({0.5, 2.0}).unsqueeze(0));
  EXPECT_NEAR(w.bce.item<double>(), (0.5 * std::log(2.0) + 2.0 * std::log(4.0)) / 2.0, 1e-6);
  EXPECT_THROW(importance_loss(logits, labels, valid, 2.0, 0.25, 0, torch::ones({1, 3})), Error);
}

TEST(Loss, NoValidObjectIsZero) {
  auto logits = logits_for({1.0, -2.0}).requires_grad_(true);
  const auto loss =
      importance_loss(logits, labels_of({1, 0}), torch::zeros({1, 2}, torch::kBool), 2.0, 0.25);
  EXPECT_EQ(loss.objects, 0);
  EXPECT_EQ(loss.total.item<double>(), 0.0);
  loss.total.backward();
  EXPECT_EQ(logits.grad().abs().sum().item<double>(), 0.0);
}

TEST(Loss, SaturatedLogitsStayFinite) {
  // p rounds to exactly 1 in float: log(1 - p) of the probability would be -inf; ours is not.
  auto logits = torch::tensor({0.0f, 200.0f}).view({1, 1, 2});
  const auto loss = importance_loss(logits, torch::zeros({1, 1}), torch::ones({1, 1}, torch::kBool),
                                    2.0, 0.25);
  EXPECT_TRUE(std::isfinite(loss.total.item<double>()));
  EXPECT_NEAR(loss.bce.item<double>(), 200.0, 1e-3);
}

TEST(Loss, FocalGradientMatchesFiniteDifferences) {
  torch::manual_seed(3);
  const auto base = torch::randn({2, 3, 2}, torch::kFloat64) * 2.0;
  const auto labels = torch::tensor({1.0, 0.0, 1.0, 0.0, 0.0, 1.0}, torch::kFloat64).view({2, 3});
  const auto valid = torch::tensor({true, true, true, true, false, true}).view({2, 3});
  auto focal = [&](const torch::Tensor& l) {
    return importance_loss(l, labels, valid, 2.0, 0.25).focal;
  };
  auto x = base.clone().requires_grad_(true);
  focal(x).backward();
  const auto analytic = x.grad();
  const double h = 1e-6;
  double max_err = 0;
  for (int64_t i = 0; i < base.numel(); ++i) {
    auto plus = base.clone(), minus = base.clone();
    plus.view(-1)[i] += h;
    minus.view(-1)[i] -= h;
    const double numeric =
        (focal(plus).item<double>() - focal(minus).item<double>()) / (2.0 * h);
    max_err = std::max(max_err, std::abs(numeric - analytic.view(-1)[i].item<double>()));
  }
  EXPECT_LT(max_err, 1e-7);
  // The padded object (batch 1, object 1) has no gradient.
  EXPECT_EQ(analytic[1][1].abs().sum().item<double>(), 0.0);
}

}  // namespace
}  // namespace toi::train
