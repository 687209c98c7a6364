#include "data/pchip.h"

#include <algorithm>
#include <cmath>
#include <string>

#include "core/error.h"

namespace toi::data {
namespace {

int sign(double v) { return (v > 0) - (v < 0); }

void require_points(const std::vector<double>& x, const std::vector<double>& y) {
  if (x.size() != y.size()) {
    throw Error("pchip: expected as many values as points, got " + std::to_string(y.size()) +
                " values for " + std::to_string(x.size()) + " points");
  }
  if (x.size() < 2) {
    throw Error("pchip: expected at least 2 points, got " + std::to_string(x.size()));
  }
  for (size_t i = 0; i < x.size(); ++i) {
    if (!std::isfinite(x[i]) || !std::isfinite(y[i]))
      throw Error("pchip: expected finite points, point " + std::to_string(i) + " is not");
    if (i > 0 && !(x[i] > x[i - 1])) {
      throw Error("pchip: expected strictly increasing x, but x[" + std::to_string(i) + "] <= x[" +
                  std::to_string(i - 1) + "]");
    }
  }
}

// pchip.m's end slope: one-sided three-point formula, kept shape-preserving.
// h1, del1: the end interval; h2, del2: its neighbour.
double end_slope(double h1, double h2, double del1, double del2) {
  double d = ((2 * h1 + h2) * del1 - h1 * del2) / (h1 + h2);
  if (sign(d) != sign(del1)) {
    d = 0;
  } else if (sign(del1) != sign(del2) && std::fabs(d) > std::fabs(3 * del1)) {
    d = 3 * del1;
  }
  return d;
}

}  // namespace

std::vector<double> pchip_slopes(const std::vector<double>& x, const std::vector<double>& y) {
  require_points(x, y);
  const size_t n = x.size();
  std::vector<double> h(n - 1), del(n - 1);
  for (size_t k = 0; k + 1 < n; ++k) {
    h[k] = x[k + 1] - x[k];
    del[k] = (y[k + 1] - y[k]) / h[k];
  }
  std::vector<double> d(n, 0.0);
  if (n == 2) {  // pchip.m's special case: linear interpolation
    d[0] = d[1] = del[0];
    return d;
  }
  // Interior: weighted harmonic mean of the neighbouring secants where they agree in sign,
  // written as pchip.m writes it (scaled by the larger |secant|, weights summing to 1).
  for (size_t i = 1; i + 1 < n; ++i) {
    if (sign(del[i - 1]) * sign(del[i]) <= 0) continue;  // extremum or flat: slope 0
    const double hs = h[i - 1] + h[i];
    const double w1 = (h[i - 1] + hs) / (3 * hs);
    const double w2 = (hs + h[i]) / (3 * hs);
    const double dmax = std::max(std::fabs(del[i - 1]), std::fabs(del[i]));
    const double dmin = std::min(std::fabs(del[i - 1]), std::fabs(del[i]));
    d[i] = dmin / (w1 * (del[i - 1] / dmax) + w2 * (del[i] / dmax));
  }
  d[0] = end_slope(h[0], h[1], del[0], del[1]);
  d[n - 1] = end_slope(h[n - 2], h[n - 3], del[n - 2], del[n - 3]);
  return d;
}

std::vector<double> pchip(const std::vector<double>& x, const std::vector<double>& y,
                          const std::vector<double>& xq) {
  const std::vector<double> d = pchip_slopes(x, y);
  std::vector<double> out;
  out.reserve(xq.size());
  for (double q : xq) {
    // The piece k with x[k] <= q < x[k+1]; below x[1] the first, from x[n-2] on the last.
    const size_t k =
        static_cast<size_t>(std::upper_bound(x.begin() + 1, x.end() - 1, q) - (x.begin() + 1));
    // pwch.m's coefficients of y[k] + d[k] s + c2 s^2 + c3 s^3, s = q - x[k], by Horner (ppval).
    const double h = x[k + 1] - x[k];
    const double del = (y[k + 1] - y[k]) / h;
    const double dzzdx = (del - d[k]) / h;
    const double dzdxdx = (d[k + 1] - del) / h;
    const double c3 = (dzdxdx - dzzdx) / h;
    const double c2 = 2 * dzzdx - dzdxdx;
    const double s = q - x[k];
    out.push_back(((c3 * s + c2) * s + d[k]) * s + y[k]);
  }
  return out;
}

}  // namespace toi::data
