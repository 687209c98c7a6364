// L2 logistic regression by Newton's method (logistic.h).
#include "baselines/logistic.h"

#include <algorithm>
#include <cmath>
#include <utility>

#include "core/error.h"

namespace toi::baselines {
namespace {

constexpr int kMaxIterations = 100;
constexpr double kGradientTolerance = 1e-8;  // max |dF / dtheta|
constexpr double kArmijo = 1e-4;             // sufficient decrease of the line search
constexpr double kMinStep = 1e-10;
// Below this predicted decrease, relative to F, the objective cannot tell steps apart in double
// precision: the full Newton step is taken (the quadratic model is exact to rounding there).
constexpr double kResolution = 1e-10;

// The problem: z [n * d] scaled rows, y [n], sample weights [n]; theta = [w (d), b].
struct Problem {
  const std::vector<double>& z;
  const std::vector<int>& y;
  const FeatureTable& table;  // its sample weights
  int64_t n = 0, d = 0;
  double c = 1;
};

double margin(const Problem& p, const std::vector<double>& theta, int64_t i) {
  const double* zi = p.z.data() + i * p.d;
  double s = theta[p.d];
  for (int64_t j = 0; j < p.d; ++j) s += theta[j] * zi[j];
  return s;
}

// F(theta) = C sum_i u_i [log(1 + e^s) - y s] + 0.5 |w|^2 (u_i the sample weight), computed stably.
double objective(const Problem& p, const std::vector<double>& theta) {
  double loss = 0;
  for (int64_t i = 0; i < p.n; ++i) {
    const double s = margin(p, theta, i);
    loss += p.table.weight(i) * (std::max(s, 0.0) + std::log1p(std::exp(-std::abs(s))) - p.y[i] * s);
  }
  double reg = 0;
  for (int64_t j = 0; j < p.d; ++j) reg += theta[j] * theta[j];
  return p.c * loss + 0.5 * reg;
}

// Gradient [d + 1] and Hessian [(d + 1)^2] of F at theta.
void derivatives(const Problem& p, const std::vector<double>& theta, std::vector<double>& grad,
                 std::vector<double>& hess) {
  const int64_t m = p.d + 1;
  grad.assign(m, 0.0);
  hess.assign(m * m, 0.0);
  std::vector<double> a(m, 1.0);  // [z_i; 1]
  for (int64_t i = 0; i < p.n; ++i) {
    std::copy(p.z.begin() + i * p.d, p.z.begin() + (i + 1) * p.d, a.begin());
    const double prob = detail::sigmoid(margin(p, theta, i));
    const double u = p.c * p.table.weight(i);
    const double r = u * (prob - p.y[i]), v = u * prob * (1.0 - prob);
    for (int64_t j = 0; j < m; ++j) {
      grad[j] += r * a[j];
      const double va = v * a[j];
      double* row = hess.data() + j * m;
      for (int64_t k = j; k < m; ++k) row[k] += va * a[k];  // upper triangle
    }
  }
  for (int64_t j = 0; j < p.d; ++j) {
    grad[j] += theta[j];
    hess[j * m + j] += 1.0;
  }
  for (int64_t j = 0; j < m; ++j)
    for (int64_t k = 0; k < j; ++k) hess[j * m + k] = hess[k * m + j];
}

// Solves H x = rhs for symmetric positive definite H [m * m] (Cholesky; a pivot <= 0 gets a
// small ridge, which only happens when every probability has saturated).
std::vector<double> solve_spd(std::vector<double> h, std::vector<double> rhs, int64_t m) {
  for (int64_t j = 0; j < m; ++j) {
    double diag = h[j * m + j];
    for (int64_t k = 0; k < j; ++k) diag -= h[j * m + k] * h[j * m + k];
    diag = std::sqrt(std::max(diag, 1e-12));
    h[j * m + j] = diag;
    for (int64_t i = j + 1; i < m; ++i) {
      double s = h[i * m + j];
      for (int64_t k = 0; k < j; ++k) s -= h[i * m + k] * h[j * m + k];
      h[i * m + j] = s / diag;
    }
  }
  for (int64_t i = 0; i < m; ++i) {  // L y = rhs
    for (int64_t k = 0; k < i; ++k) rhs[i] -= h[i * m + k] * rhs[k];
    rhs[i] /= h[i * m + i];
  }
  for (int64_t i = m - 1; i >= 0; --i) {  // L^T x = y
    for (int64_t k = i + 1; k < m; ++k) rhs[i] -= h[k * m + i] * rhs[k];
    rhs[i] /= h[i * m + i];
  }
  return rhs;
}

double max_abs(const std::vector<double>& v) {
  double m = 0;
  for (double x : v) m = std::max(m, std::abs(x));
  return m;
}

// theta + t * step with the largest t in {1, 1/2, ...} giving sufficient decrease (Armijo), or
// the full step when the predicted decrease is below F's rounding. Returns false when no step
// >= kMinStep decreases F.
bool line_search(const Problem& p, const std::vector<double>& grad, const std::vector<double>& step,
                 std::vector<double>& theta) {
  const double f0 = objective(p, theta);
  double slope = 0;
  for (size_t j = 0; j < step.size(); ++j) slope += grad[j] * step[j];
  std::vector<double> trial(theta.size());
  if (-slope <= kResolution * (1.0 + std::abs(f0))) {
    for (size_t j = 0; j < theta.size(); ++j) theta[j] += step[j];
    return true;
  }
  for (double t = 1.0; t >= kMinStep; t *= 0.5) {
    for (size_t j = 0; j < theta.size(); ++j) trial[j] = theta[j] + t * step[j];
    if (objective(p, trial) <= f0 + kArmijo * t * slope) {
      theta = trial;
      return true;
    }
  }
  return false;
}

// Newton's method from theta = 0; returns the Newton steps taken.
int newton(const Problem& p, std::vector<double>& theta) {
  theta.assign(p.d + 1, 0.0);
  std::vector<double> grad, hess;
  for (int it = 0; it < kMaxIterations; ++it) {
    derivatives(p, theta, grad, hess);
    if (max_abs(grad) < kGradientTolerance) return it;
    std::vector<double> step = solve_spd(hess, grad, p.d + 1);
    for (double& s : step) s = -s;
    if (!line_search(p, grad, step, theta)) return it + 1;
  }
  return kMaxIterations;
}

const char* scaling_name(LogisticModel::Scaling s) {
  return s == LogisticModel::Scaling::kStandard ? "standard" : "min_max";
}

}  // namespace

LogisticModel::LogisticModel(std::string kind, std::string feature_set, Scaling scaling,
                             const BaselineConfig& config)
    : kind_(std::move(kind)),
      feature_set_(std::move(feature_set)),
      scaling_(scaling),
      c_(config.logreg_c),
      names_(feature_names(feature_set_, config)) {}

void LogisticModel::fit(const FeatureTable& train) {
  detail::check_trainable(train, names_, kind_);
  scaler_ = scaling_ == Scaling::kStandard ? detail::Scaler::standard(train)
                                           : detail::Scaler::min_max(train);
  const std::vector<double> z = scaler_.apply(train);
  const Problem problem{z, train.labels, train, train.rows(), train.cols(), c_};
  std::vector<double> theta;
  iterations_ = newton(problem, theta);
  weights_.assign(theta.begin(), theta.end() - 1);
  intercept_ = theta.back();
  fitted_ = true;
}

std::vector<double> LogisticModel::score(const FeatureTable& x) const {
  detail::check_fitted(fitted_, kind_);
  detail::check_columns(x, names_, kind_);
  const std::vector<double> z = scaler_.apply(x);
  const int64_t d = x.cols();
  std::vector<double> scores(static_cast<size_t>(x.rows()));
  for (int64_t i = 0; i < x.rows(); ++i) {
    double s = intercept_;
    for (int64_t j = 0; j < d; ++j) s += weights_[j] * z[i * d + j];
    scores[i] = detail::sigmoid(s);
  }
  return scores;
}

nlohmann::json LogisticModel::save() const {
  detail::check_fitted(fitted_, kind_);
  nlohmann::json state = detail::state_head(kind_, feature_set_, names_);
  state["scaling"] = scaling_name(scaling_);
  state["scaler"] = scaler_.to_json();
  state["weights"] = weights_;
  state["intercept"] = intercept_;
  state["c"] = c_;
  state["iterations"] = iterations_;
  return state;
}

void LogisticModel::load(const nlohmann::json& state) {
  detail::read_state(state, kind_, names_, [&] {
    const std::string scaling = state.at("scaling").get<std::string>();
    if (scaling != scaling_name(scaling_))
      throw Error("baselines::" + kind_, 0,
                  "state scaling '" + scaling + "' (expected '" + scaling_name(scaling_) + "')");
    detail::Scaler scaler = detail::Scaler::from_json(state.at("scaler"), names_.size());
    auto weights = state.at("weights").get<std::vector<double>>();
    if (weights.size() != names_.size())
      throw Error("baselines::" + kind_, 0,
                  "state has " + std::to_string(weights.size()) + " weights (expected " +
                      std::to_string(names_.size()) + ")");
    intercept_ = state.at("intercept").get<double>();
    c_ = state.value("c", c_);
    iterations_ = state.value("iterations", 0);
    scaler_ = std::move(scaler);
    weights_ = std::move(weights);
    fitted_ = true;
  });
}

std::unique_ptr<BoxModel> make_logreg_model(const BaselineConfig& config) {
  return std::make_unique<LogisticModel>("logreg", "box", LogisticModel::Scaling::kStandard,
                                         config);
}

}  // namespace toi::baselines
