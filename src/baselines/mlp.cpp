// The MLP baseline (mlp.h): forward, backward and Adam over contiguous float arrays.
#include "baselines/mlp.h"

#include <algorithm>
#include <cmath>
#include <utility>

#include "core/error.h"

namespace toi::baselines {
namespace {

using Layer = MlpModel::Layer;
using Floats = std::vector<float>;

constexpr double kBeta1 = 0.9, kBeta2 = 0.999, kAdamEps = 1e-8;
constexpr int kScoreChunk = 1024;  // rows per forward pass when scoring

// splitmix64 (Steele, Lea, Flood 2014): a portable stream (std:: distributions are not).
class Rng {
 public:
  explicit Rng(uint64_t seed) : state_(seed) {}
  uint64_t next() {
    uint64_t z = (state_ += 0x9e3779b97f4a7c15ULL);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
    return z ^ (z >> 31);
  }
  double uniform() { return static_cast<double>(next() >> 11) * 0x1.0p-53; }  // [0, 1)
  uint64_t below(uint64_t n) { return next() % n; }  // [0, n); bias < n / 2^64

 private:
  uint64_t state_;
};

// He-uniform weights, zero biases: d -> hidden x layers -> 1.
std::vector<Layer> init_layers(int d, const BaselineConfig& config, Rng& rng) {
  std::vector<Layer> layers;
  int in = d;
  for (int l = 0; l <= config.mlp_layers; ++l) {
    const int out = l < config.mlp_layers ? config.mlp_hidden : 1;
    Layer layer{in, out, Floats(static_cast<size_t>(in) * out), Floats(out, 0.f)};
    const double bound = std::sqrt(6.0 / in);
    for (float& w : layer.w) w = static_cast<float>((2.0 * rng.uniform() - 1.0) * bound);
    layers.push_back(std::move(layer));
    in = out;
  }
  return layers;
}

// out [rows * layer.out] = in [rows * layer.in] W + b. Rows go four at a time, so that each
// weight row is loaded once per four.
void affine_forward(const Layer& layer, const float* x, int rows, float* y) {
  const size_t in = layer.in, out = layer.out;
  for (int r = 0; r < rows; ++r) std::copy(layer.b.begin(), layer.b.end(), y + r * out);
  int r = 0;
  for (; r + 4 <= rows; r += 4) {
    float* y0 = y + r * out;
    float *y1 = y0 + out, *y2 = y1 + out, *y3 = y2 + out;
    for (size_t k = 0; k < in; ++k) {
      const float a0 = x[r * in + k], a1 = x[(r + 1) * in + k], a2 = x[(r + 2) * in + k],
                  a3 = x[(r + 3) * in + k];
      const float* w = layer.w.data() + k * out;
      for (size_t j = 0; j < out; ++j) {
        y0[j] += a0 * w[j];
        y1[j] += a1 * w[j];
        y2[j] += a2 * w[j];
        y3[j] += a3 * w[j];
      }
    }
  }
  for (; r < rows; ++r)
    for (size_t k = 0; k < in; ++k) {
      const float a = x[r * in + k];
      const float* w = layer.w.data() + k * out;
      for (size_t j = 0; j < out; ++j) y[r * out + j] += a * w[j];
    }
}

// acts[0] = inputs [rows * d]; acts[l + 1] = layer l's output (ReLU but for the last: logits).
void forward(const std::vector<Layer>& layers, int rows, std::vector<Floats>& acts) {
  acts.resize(layers.size() + 1);
  for (size_t l = 0; l < layers.size(); ++l) {
    acts[l + 1].resize(static_cast<size_t>(rows) * layers[l].out);
    affine_forward(layers[l], acts[l].data(), rows, acts[l + 1].data());
    if (l + 1 < layers.size())
      for (float& v : acts[l + 1]) v = std::max(v, 0.f);
  }
}

// Gradients of one layer, accumulated over a batch.
struct LayerGrad {
  Floats w, b;
};

// grad += a^T delta (a [rows * in], delta [rows * out]); bias grad += column sums of delta.
// Rows go four at a time, so that each gradient row is loaded and stored once per four.
void accumulate_grad(const Layer& layer, const float* a, const float* delta, int rows,
                     LayerGrad& g) {
  const size_t in = layer.in, out = layer.out;
  for (int r = 0; r < rows; ++r)
    for (size_t j = 0; j < out; ++j) g.b[j] += delta[r * out + j];
  int r = 0;
  for (; r + 4 <= rows; r += 4) {
    const float* d0 = delta + r * out;
    const float *d1 = d0 + out, *d2 = d1 + out, *d3 = d2 + out;
    for (size_t k = 0; k < in; ++k) {
      const float a0 = a[r * in + k], a1 = a[(r + 1) * in + k], a2 = a[(r + 2) * in + k],
                  a3 = a[(r + 3) * in + k];
      if (a0 == 0.f && a1 == 0.f && a2 == 0.f && a3 == 0.f) continue;  // ReLU zeros
      float* gw = g.w.data() + k * out;
      for (size_t j = 0; j < out; ++j) gw[j] += a0 * d0[j] + a1 * d1[j] + a2 * d2[j] + a3 * d3[j];
    }
  }
  for (; r < rows; ++r)
    for (size_t k = 0; k < in; ++k) {
      const float ak = a[r * in + k];
      float* gw = g.w.data() + k * out;
      for (size_t j = 0; j < out; ++j) gw[j] += ak * delta[r * out + j];
    }
}

// delta_in [rows * in] = (delta W^T) * relu'(a): a = the layer's (post-ReLU) input. Outputs go
// four at a time, so that each delta_in row is loaded and stored once per four.
void backprop_delta(const Layer& layer, const float* a, const float* delta, int rows,
                    Floats& delta_in) {
  const size_t in = layer.in, out = layer.out;
  Floats wt(layer.w.size());  // W^T [out * in]: contiguous rows for the sums below
  for (size_t k = 0; k < in; ++k)
    for (size_t j = 0; j < out; ++j) wt[j * in + k] = layer.w[k * out + j];
  delta_in.assign(static_cast<size_t>(rows) * in, 0.f);
  for (int r = 0; r < rows; ++r) {
    float* di = delta_in.data() + r * in;
    const float* dr = delta + r * out;
    size_t j = 0;
    for (; j + 4 <= out; j += 4) {
      const float* w0 = wt.data() + j * in;
      const float *w1 = w0 + in, *w2 = w1 + in, *w3 = w2 + in;
      for (size_t k = 0; k < in; ++k)
        di[k] += dr[j] * w0[k] + dr[j + 1] * w1[k] + dr[j + 2] * w2[k] + dr[j + 3] * w3[k];
    }
    for (; j < out; ++j)
      for (size_t k = 0; k < in; ++k) di[k] += dr[j] * wt[j * in + k];
    const float* ar = a + r * in;
    for (size_t k = 0; k < in; ++k)
      if (ar[k] <= 0.f) di[k] = 0.f;
  }
}

// Mean-BCE gradients of every layer for one batch (acts from forward, labels and sample weights
// [rows]: each row's term times its weight, divided by the rows).
void backward(const std::vector<Layer>& layers, const std::vector<Floats>& acts,
              const Floats& labels, const Floats& weights, int rows, std::vector<LayerGrad>& grads) {
  Floats delta(rows), delta_in;
  const Floats& logits = acts.back();
  for (int r = 0; r < rows; ++r)
    delta[r] = static_cast<float>(weights[r] * (detail::sigmoid(logits[r]) - labels[r]) / rows);
  for (size_t l = layers.size(); l-- > 0;) {
    LayerGrad& g = grads[l];
    std::fill(g.w.begin(), g.w.end(), 0.f);
    std::fill(g.b.begin(), g.b.end(), 0.f);
    accumulate_grad(layers[l], acts[l].data(), delta.data(), rows, g);
    if (l == 0) break;
    backprop_delta(layers[l], acts[l].data(), delta.data(), rows, delta_in);
    delta.swap(delta_in);
  }
}

// Adam with coupled L2 weight decay (torch.optim.Adam): g += wd p; m, v moments;
// p -= lr / (1 - b1^t) * m / (sqrt(v) / sqrt(1 - b2^t) + eps).
class Adam {
 public:
  Adam(const std::vector<Layer>& layers, double lr, double weight_decay)
      : lr_(lr), weight_decay_(weight_decay) {
    for (const Layer& l : layers) {
      m_.push_back({Floats(l.w.size(), 0.f), Floats(l.b.size(), 0.f)});
      v_.push_back({Floats(l.w.size(), 0.f), Floats(l.b.size(), 0.f)});
    }
  }
  void step(std::vector<Layer>& layers, const std::vector<LayerGrad>& grads) {
    ++t_;
    const float step_size = static_cast<float>(lr_ / (1.0 - std::pow(kBeta1, t_)));
    const float inv_bc2 = static_cast<float>(1.0 / std::sqrt(1.0 - std::pow(kBeta2, t_)));
    for (size_t l = 0; l < layers.size(); ++l) {
      update(layers[l].w, grads[l].w, m_[l].w, v_[l].w, step_size, inv_bc2);
      update(layers[l].b, grads[l].b, m_[l].b, v_[l].b, step_size, inv_bc2);
    }
  }

 private:
  void update(Floats& p, const Floats& g, Floats& m, Floats& v, float step_size,
              float inv_bc2) const {
    const float wd = static_cast<float>(weight_decay_), b1 = static_cast<float>(kBeta1),
                b2 = static_cast<float>(kBeta2), eps = static_cast<float>(kAdamEps);
    for (size_t i = 0; i < p.size(); ++i) {
      const float gi = g[i] + wd * p[i];
      m[i] = b1 * m[i] + (1.f - b1) * gi;
      v[i] = b2 * v[i] + (1.f - b2) * gi * gi;
      p[i] -= step_size * m[i] / (std::sqrt(v[i]) * inv_bc2 + eps);
    }
  }
  double lr_, weight_decay_;
  int64_t t_ = 0;
  std::vector<LayerGrad> m_, v_;
};

std::vector<LayerGrad> zero_grads(const std::vector<Layer>& layers) {
  std::vector<LayerGrad> grads;
  for (const Layer& l : layers) grads.push_back({Floats(l.w.size()), Floats(l.b.size())});
  return grads;
}

// Copies rows order[first, first + rows) of z [n * d] and their labels and weights into a batch.
void gather(const Floats& z, const FeatureTable& table, const std::vector<int64_t>& order,
            size_t first, int rows, int d, Floats& x, Floats& y, Floats& u) {
  x.resize(static_cast<size_t>(rows) * d);
  y.resize(rows);
  u.resize(rows);
  for (int r = 0; r < rows; ++r) {
    const int64_t i = order[first + r];
    std::copy(z.begin() + i * d, z.begin() + (i + 1) * d, x.begin() + static_cast<size_t>(r) * d);
    y[r] = static_cast<float>(table.labels[i]);
    u[r] = static_cast<float>(table.weight(i));
  }
}

void shuffle(std::vector<int64_t>& order, Rng& rng) {
  for (size_t i = order.size(); i > 1; --i) std::swap(order[i - 1], order[rng.below(i)]);
}

Layer read_layer(const nlohmann::json& j) {
  Layer layer{j.at("in").get<int>(), j.at("out").get<int>(), j.at("w").get<Floats>(),
              j.at("b").get<Floats>()};
  if (layer.in < 1 || layer.out < 1 ||
      layer.w.size() != static_cast<size_t>(layer.in) * layer.out ||
      layer.b.size() != static_cast<size_t>(layer.out))
    throw Error("baselines::mlp", 0,
                "layer of " + std::to_string(layer.in) + " -> " + std::to_string(layer.out) +
                    " with " + std::to_string(layer.w.size()) + " weights and " +
                    std::to_string(layer.b.size()) + " biases (expected in * out and out)");
  return layer;
}

// The layers chain from d inputs to one logit.
void check_chain(const std::vector<Layer>& layers, int d) {
  int in = d;
  for (const Layer& l : layers) {
    if (l.in != in)
      throw Error("baselines::mlp", 0,
                  "layer input " + std::to_string(l.in) + " (expected " + std::to_string(in) + ")");
    in = l.out;
  }
  if (layers.empty() || in != 1)
    throw Error("baselines::mlp", 0,
                "state's last layer has " + std::to_string(in) + " outputs (expected 1)");
}

}  // namespace

MlpModel::MlpModel(const BaselineConfig& config)
    : config_(config), names_(feature_names("box", config)) {}

void MlpModel::fit(const FeatureTable& train) {
  detail::check_trainable(train, names_, kind());
  scaler_ = detail::Scaler::standard(train);
  const Floats z = scaler_.apply_float(train);
  const int d = static_cast<int>(train.cols());
  Rng rng(static_cast<uint64_t>(config_.seed));
  layers_ = init_layers(d, config_, rng);
  Adam adam(layers_, config_.mlp_lr, config_.mlp_weight_decay);
  std::vector<LayerGrad> grads = zero_grads(layers_);
  std::vector<int64_t> order(static_cast<size_t>(train.rows()));
  for (size_t i = 0; i < order.size(); ++i) order[i] = static_cast<int64_t>(i);
  std::vector<Floats> acts(1);  // acts[0]: the batch's inputs
  Floats y, u;
  for (int epoch = 0; epoch < config_.mlp_epochs; ++epoch) {
    shuffle(order, rng);
    for (size_t first = 0; first < order.size(); first += config_.mlp_batch) {
      const int rows = static_cast<int>(std::min<size_t>(config_.mlp_batch, order.size() - first));
      gather(z, train, order, first, rows, d, acts[0], y, u);
      forward(layers_, rows, acts);
      backward(layers_, acts, y, u, rows, grads);
      adam.step(layers_, grads);
    }
  }
}

std::vector<double> MlpModel::score(const FeatureTable& x) const {
  detail::check_fitted(!layers_.empty(), kind());
  detail::check_columns(x, names_, kind());
  const Floats z = scaler_.apply_float(x);
  const int d = static_cast<int>(x.cols());
  std::vector<double> scores(static_cast<size_t>(x.rows()));
  std::vector<Floats> acts(1);
  for (int64_t first = 0; first < x.rows(); first += kScoreChunk) {
    const int rows = static_cast<int>(std::min<int64_t>(kScoreChunk, x.rows() - first));
    acts[0].assign(z.begin() + first * d, z.begin() + (first + rows) * d);
    forward(layers_, rows, acts);
    for (int r = 0; r < rows; ++r) scores[first + r] = detail::sigmoid(acts.back()[r]);
  }
  return scores;
}

nlohmann::json MlpModel::save() const {
  detail::check_fitted(!layers_.empty(), kind());
  nlohmann::json state = detail::state_head(kind(), feature_set(), names_);
  state["scaler"] = scaler_.to_json();
  nlohmann::json layers = nlohmann::json::array();
  for (const Layer& l : layers_)
    layers.push_back({{"in", l.in}, {"out", l.out}, {"w", l.w}, {"b", l.b}});
  state["layers"] = std::move(layers);
  return state;
}

void MlpModel::load(const nlohmann::json& state) {
  detail::read_state(state, kind(), names_, [&] {
    detail::Scaler scaler = detail::Scaler::from_json(state.at("scaler"), names_.size());
    std::vector<Layer> layers;
    for (const auto& j : state.at("layers")) layers.push_back(read_layer(j));
    check_chain(layers, static_cast<int>(names_.size()));
    scaler_ = std::move(scaler);
    layers_ = std::move(layers);
  });
}

}  // namespace toi::baselines
