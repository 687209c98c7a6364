#pragma once
// MATLAB-compatible piecewise cubic Hermite interpolation (`pchip`, and `interp1(..., 'pchip')`),
// used to spread Ohn-Bar's every-10th-frame ranks along a track as his code does.
#include <vector>

namespace toi::data {

// The values at `xq` of MATLAB's pchip through (x[i], y[i]), as `interp1(x, y, xq, 'pchip')`.
//   x strictly increasing, finite; y finite, same length; at least 2 points (else toi::Error).
//   Slopes (Fritsch-Carlson, as pchip.m): h_k = x[k+1]-x[k], del_k = (y[k+1]-y[k]) / h_k.
//     interior point k: 0 when del_{k-1} and del_k differ in sign or one is 0; else the
//       weighted harmonic mean (w1 + w2) / (w1 / del_{k-1} + w2 / del_k),
//       w1 = 2 h_k + h_{k-1}, w2 = h_k + 2 h_{k-1}.
//     ends: the three-point, shape-preserving formula d = ((2 h1 + h2) del1 - h1 del2) / (h1 + h2)
//       (h1, del1 of the end interval, h2, del2 of its neighbour); d = 0 if its sign differs
//       from del1's; d = 3 del1 if del1 and del2 differ in sign and |d| > |3 del1|.
//     two points: both slopes are del_0, so the interpolant is the straight line.
//   Each interval [x[k], x[k+1]) is the cubic Hermite piece with those end values and slopes;
//   xq below x[0] or above x.back() uses the first or last piece (extrapolation, as
//   interp1's 'pchip' does by default). A monotone y gives a monotone interpolant on [x0, xn].
std::vector<double> pchip(const std::vector<double>& x, const std::vector<double>& y,
                          const std::vector<double>& xq);

// The slopes d[i] = P'(x[i]) pchip uses (same rules and requirements as pchip).
std::vector<double> pchip_slopes(const std::vector<double>& x, const std::vector<double>& y);

}  // namespace toi::data
