#include "model/roi_pool.h"

#include <algorithm>
#include <cmath>
#include <vector>

#include "core/error.h"

namespace toi::model {
namespace {

constexpr int64_t kChunk = 32;  // boxes per gather (bounds the temporary memory)

// Bin edges of torchvision's roi_pool along one axis, for every box: index [K, R, width] of the
// cells of each bin (the last cell repeated to pad), and empty [K, R] for bins with no cell.
struct AxisBins {
  torch::Tensor index;  // int64 [K, R, width]
  torch::Tensor empty;  // bool [K, R]
};

AxisBins axis_bins(const torch::Tensor& lo, const torch::Tensor& hi, int64_t bins, double scale,
                   int64_t size) {
  const int64_t k = lo.size(0);
  auto lo_a = lo.accessor<float, 1>();
  auto hi_a = hi.accessor<float, 1>();
  std::vector<int64_t> start(k * bins), end(k * bins);
  int64_t width = 1;
  for (int64_t i = 0; i < k; ++i) {
    const int64_t s = static_cast<int64_t>(std::round(lo_a[i] * scale));
    const int64_t e = static_cast<int64_t>(std::round(hi_a[i] * scale));
    const double bin = static_cast<double>(std::max<int64_t>(e - s + 1, 1)) / static_cast<double>(bins);
    for (int64_t p = 0; p < bins; ++p) {
      const int64_t a = std::clamp<int64_t>(static_cast<int64_t>(std::floor(p * bin)) + s, 0, size);
      const int64_t b = std::clamp<int64_t>(static_cast<int64_t>(std::ceil((p + 1) * bin)) + s, 0, size);
      start[i * bins + p] = a;
      end[i * bins + p] = b;
      width = std::max(width, b - a);
    }
  }
  torch::Tensor index = torch::empty({k, bins, width}, torch::kLong);
  torch::Tensor empty = torch::empty({k, bins}, torch::kBool);
  auto ia = index.accessor<int64_t, 3>();
  auto ea = empty.accessor<bool, 2>();
  for (int64_t i = 0; i < k; ++i) {
    for (int64_t p = 0; p < bins; ++p) {
      const int64_t a = start[i * bins + p], b = end[i * bins + p];
      ea[i][p] = b <= a;
      for (int64_t j = 0; j < width; ++j) ia[i][p][j] = b <= a ? 0 : a + std::min(j, b - a - 1);
    }
  }
  return {index, empty};
}

// Max ROI pooling of x [K, C, H, W] (one map per box), separably: max over each bin's columns,
// then over its rows (max, not amax: the gradient goes to one cell per bin, as torchvision's).
torch::Tensor roi_max(const torch::Tensor& x, const torch::Tensor& boxes, int64_t r, double scale) {
  const int64_t k = x.size(0), c = x.size(1), h = x.size(2), w = x.size(3);
  torch::Tensor b = boxes.to(torch::kCPU, torch::kFloat).contiguous();
  AxisBins cols = axis_bins(b.select(1, 0).contiguous(), b.select(1, 2).contiguous(), r, scale, w);
  AxisBins rows = axis_bins(b.select(1, 1).contiguous(), b.select(1, 3).contiguous(), r, scale, h);
  const int64_t bw = cols.index.size(2), bh = rows.index.size(2);
  torch::Tensor col_index = cols.index.to(x.device()).view({k, 1, 1, r * bw}).expand({k, c, h, r * bw});
  torch::Tensor per_col = std::get<0>(x.gather(3, col_index).view({k, c, h, r, bw}).max(4));  // [K,C,H,R]
  torch::Tensor row_index = rows.index.to(x.device()).view({k, 1, r * bh, 1}).expand({k, c, r * bh, r});
  torch::Tensor out = std::get<0>(per_col.gather(2, row_index).view({k, c, r, bh, r}).max(3));  // [K,C,R,R]
  torch::Tensor empty = (rows.empty.unsqueeze(2) | cols.empty.unsqueeze(1)).to(x.device());  // [K,R,R]
  return out.masked_fill(empty.unsqueeze(1), 0.0);
}

// ROI align (aligned = true, 2 x 2 samples per bin): bilinear samples of x [K, C, H, W].
torch::Tensor roi_align(const torch::Tensor& x, const torch::Tensor& boxes, int64_t r, double scale) {
  constexpr int64_t kSamples = 2;
  const int64_t k = x.size(0), h = x.size(2), w = x.size(3);
  torch::Tensor b = boxes.to(x.device(), torch::kFloat);
  const int64_t n = r * kSamples;
  // Sample offsets in units of the box size: (j + 0.5) / n for j in [0, n).
  torch::Tensor frac = (torch::arange(n, b.options()) + 0.5) / static_cast<double>(n);
  auto coords = [&](int64_t lo, int64_t hi) {  // [K, n] sample coordinates in map cells
    torch::Tensor start = b.select(1, lo) * scale - 0.5;
    torch::Tensor size = (b.select(1, hi) - b.select(1, lo)) * scale;
    return start.unsqueeze(1) + size.unsqueeze(1) * frac.unsqueeze(0);
  };
  torch::Tensor xs = coords(0, 2), ys = coords(1, 3);
  // torchvision: samples beyond one cell outside the map are 0; the rest are clamped.
  torch::Tensor inside = ((ys >= -1.0) & (ys <= h)).unsqueeze(2) & ((xs >= -1.0) & (xs <= w)).unsqueeze(1);
  auto normalise = [](const torch::Tensor& v, int64_t size) {
    return size > 1 ? v.clamp(0.0, size - 1.0) * (2.0 / (size - 1.0)) - 1.0 : torch::zeros_like(v);
  };
  torch::Tensor gx = normalise(xs, w).unsqueeze(1).expand({k, n, n});
  torch::Tensor gy = normalise(ys, h).unsqueeze(2).expand({k, n, n});
  torch::Tensor grid = torch::stack({gx, gy}, 3);  // [K, n, n, 2] (x, y)
  namespace F = torch::nn::functional;
  torch::Tensor samples = F::grid_sample(
      x, grid.to(x.dtype()),
      F::GridSampleFuncOptions().mode(torch::kBilinear).padding_mode(torch::kBorder).align_corners(true));
  samples = samples * inside.unsqueeze(1).to(samples.dtype());
  return torch::avg_pool2d(samples, kSamples);
}

}  // namespace

torch::Tensor roi_pool(const torch::Tensor& maps, const torch::Tensor& boxes, const torch::Tensor& map_index,
                       int64_t output_size, double spatial_scale, const std::string& mode) {
  if (maps.dim() != 4 || boxes.dim() != 2 || boxes.size(1) != 4)
    throw Error("roi_pool: expected maps [M, C, h, w] and boxes [K, 4], got " +
                std::to_string(maps.dim()) + "-d maps and " + std::to_string(boxes.dim()) + "-d boxes");
  if (!map_index.defined() && maps.size(0) != boxes.size(0))
    throw Error("roi_pool: without map_index, maps and boxes need the same count (" +
                std::to_string(maps.size(0)) + " vs " + std::to_string(boxes.size(0)) + ")");
  if (mode != "max" && mode != "align") throw Error("roi_pool: mode '" + mode + "' (expected max | align)");
  const int64_t k = boxes.size(0);
  if (k == 0) return torch::zeros({0, maps.size(1), output_size, output_size}, maps.options());
  std::vector<torch::Tensor> parts;
  for (int64_t s = 0; s < k; s += kChunk) {
    const int64_t len = std::min(kChunk, k - s);
    torch::Tensor bx = boxes.narrow(0, s, len);
    torch::Tensor x = map_index.defined() ? maps.index_select(0, map_index.narrow(0, s, len).to(maps.device()))
                                          : maps.narrow(0, s, len);
    x = x.contiguous();
    parts.push_back(mode == "max" ? roi_max(x, bx, output_size, spatial_scale)
                                  : roi_align(x, bx, output_size, spatial_scale));
  }
  return parts.size() == 1 ? parts[0] : torch::cat(parts, 0);
}

}  // namespace toi::model
