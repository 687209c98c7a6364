#include "model/roi_pool.h"

#include <ATen/Parallel.h>

#include <algorithm>
#include <cmath>
#include <vector>

#include "core/error.h"

namespace toi::model {
namespace {

constexpr int64_t kChunk = 32;  // boxes per ROI-align call (bounds the temporary memory)

// Bin edges of torchvision's roi_pool along one axis for every box: bins [start, end) of map
// cells, clipped to [0, size); end <= start is an empty bin.
std::vector<int64_t> axis_edges(const torch::Tensor& lo, const torch::Tensor& hi, int64_t bins, double scale,
                                int64_t size) {
  const int64_t k = lo.size(0);
  auto lo_a = lo.accessor<float, 1>();
  auto hi_a = hi.accessor<float, 1>();
  std::vector<int64_t> edges(2 * k * bins);  // (start, end) per box and bin
  for (int64_t i = 0; i < k; ++i) {
    const int64_t s = static_cast<int64_t>(std::round(lo_a[i] * scale));
    const int64_t e = static_cast<int64_t>(std::round(hi_a[i] * scale));
    const double bin = static_cast<double>(std::max<int64_t>(e - s + 1, 1)) / static_cast<double>(bins);
    for (int64_t p = 0; p < bins; ++p) {
      edges[2 * (i * bins + p)] = std::clamp<int64_t>(static_cast<int64_t>(std::floor(p * bin)) + s, 0, size);
      edges[2 * (i * bins + p) + 1] = std::clamp<int64_t>(static_cast<int64_t>(std::ceil((p + 1) * bin)) + s, 0, size);
    }
  }
  return edges;
}

// index [K] int64 of maps in [0, maps) (else a toi::Error naming the bad one) -> its values.
const int64_t* checked_index(const torch::Tensor& index, int64_t maps) {
  const int64_t* mi = index.data_ptr<int64_t>();
  for (int64_t i = 0; i < index.size(0); ++i)
    if (mi[i] < 0 || mi[i] >= maps)
      throw Error("roi_pool: map_index " + std::to_string(mi[i]) + " out of range [0, " + std::to_string(maps) + ")");
  return mi;
}

// Every box's bins, for both max paths: (start, end) map cells per box and bin along x (cols)
// and y (rows) from axis_edges, and each box's map (index checked against `maps`).
struct BoxBins {
  std::vector<int64_t> cols, rows;
  const int64_t* map = nullptr;  // [K]
};
BoxBins box_bins(const torch::Tensor& boxes, const torch::Tensor& index, int64_t r, double scale, int64_t h,
                 int64_t w, int64_t maps) {
  const torch::Tensor b = boxes.to(torch::kCPU, torch::kFloat).contiguous();
  return {axis_edges(b.select(1, 0).contiguous(), b.select(1, 2).contiguous(), r, scale, w),
          axis_edges(b.select(1, 1).contiguous(), b.select(1, 3).contiguous(), r, scale, h), checked_index(index, maps)};
}

// Max ROI pooling straight from the maps (no per-box copy), for training: a loop over boxes x
// channels. maps: [M, C, h, w]; boxes: [K, 4]; index: [K] int64 (checked) -> [K, C, R, R] fp32,
// and in `argmax` the flat index y * w + x of each output's max in its map plane (-1: empty bin).
torch::Tensor roi_max_forward(const torch::Tensor& maps, const torch::Tensor& boxes, const torch::Tensor& index,
                              int64_t r, double scale, torch::Tensor& argmax) {
  const torch::Tensor x = maps.to(torch::kFloat).contiguous();
  const int64_t k = boxes.size(0), c = x.size(1), h = x.size(2), w = x.size(3);
  const BoxBins bins = box_bins(boxes, index, r, scale, h, w, x.size(0));
  const std::vector<int64_t>& cols = bins.cols;
  const std::vector<int64_t>& rows = bins.rows;
  const int64_t* mi = bins.map;
  torch::Tensor out = torch::empty({k, c, r, r}, x.options());
  argmax = torch::empty({k, c, r, r}, torch::kInt);
  const float* src = x.data_ptr<float>();
  float* dst = out.data_ptr<float>();
  int32_t* arg = argmax.data_ptr<int32_t>();
  at::parallel_for(0, k * c, 64, [&](int64_t begin, int64_t end) {
    for (int64_t kc = begin; kc < end; ++kc) {
      const int64_t box = kc / c, channel = kc % c;
      const float* plane = src + (mi[box] * c + channel) * h * w;
      float* o = dst + kc * r * r;
      for (int64_t py = 0; py < r; ++py) {
        const int64_t y0 = rows[2 * (box * r + py)], y1 = rows[2 * (box * r + py) + 1];
        for (int64_t px = 0; px < r; ++px) {
          const int64_t x0 = cols[2 * (box * r + px)], x1 = cols[2 * (box * r + px) + 1];
          float best = 0.0f;
          int64_t where = -1;
          for (int64_t yy = y0; yy < y1; ++yy)
            for (int64_t xx = x0; xx < x1; ++xx) {
              const float v = plane[yy * w + xx];
              if (where < 0 || v > best) {  // the first max wins, as in torchvision
                best = v;
                where = yy * w + xx;
              }
            }
          o[py * r + px] = best;
          arg[kc * r * r + py * r + px] = static_cast<int32_t>(where);
        }
      }
    }
  });
  return out;
}

// best[i] = v[i] when v[i] > best[i]: roi_max_forward's comparison, channel by channel (the
// first of equal values stays; a NaN never replaces), vectorised across channels.
__attribute__((target_clones("avx512f", "avx2", "default"))) void max_into(float* best, const float* v, int64_t n) {
  for (int64_t i = 0; i < n; ++i) best[i] = v[i] > best[i] ? v[i] : best[i];
}

// One bin's max for every channel: out [C] = 0 for an empty bin, else its first cell's channels,
// then max_into each further cell in roi_max_forward's order. map: [h, w, C].
void bin_channels(const float* map, int64_t w, int64_t c, int64_t y0, int64_t y1, int64_t x0, int64_t x1, float* out) {
  if (y1 <= y0 || x1 <= x0) {
    std::fill(out, out + c, 0.0f);
    return;
  }
  std::copy(map + (y0 * w + x0) * c, map + (y0 * w + x0 + 1) * c, out);
  for (int64_t yy = y0; yy < y1; ++yy)
    for (int64_t xx = yy == y0 ? x0 + 1 : x0; xx < x1; ++xx) max_into(out, map + (yy * w + xx) * c, c);
}

// roi_max_forward without the argmax (inference), every channel of a bin at once: the maps
// cells-first [M, h, w, C] (free when they are channels-last); 16 bins of a box at a time into a
// buffer [16, C], written to [K, C, R, R] 16 bins a channel. The same values to the bit (RoiPool
// tests); at paper size (10 boxes, 512 x 10 x 10 maps) one call took 1.3-1.6 ms plane by plane.
torch::Tensor roi_max_channels(const torch::Tensor& maps, const torch::Tensor& boxes, const torch::Tensor& index,
                               int64_t r, double scale) {
  constexpr int64_t kBins = 16;  // bins a job
  const torch::Tensor x = maps.to(torch::kFloat).permute({0, 2, 3, 1}).contiguous();  // [M, h, w, C]
  const int64_t k = boxes.size(0), h = x.size(1), w = x.size(2), c = x.size(3), cells = r * r;
  const BoxBins bins = box_bins(boxes, index, r, scale, h, w, x.size(0));
  const std::vector<int64_t>& cols = bins.cols;
  const std::vector<int64_t>& rows = bins.rows;
  const int64_t* mi = bins.map;
  torch::Tensor out = torch::empty({k, c, r, r});
  const float* src = x.data_ptr<float>();
  float* dst = out.data_ptr<float>();
  const int64_t jobs_per_box = (cells + kBins - 1) / kBins;
  at::parallel_for(0, k * jobs_per_box, 1, [&](int64_t begin, int64_t end) {
    std::vector<float> buffer(static_cast<size_t>(kBins * c));  // [16, C]
    for (int64_t job = begin; job < end; ++job) {
      const int64_t box = job / jobs_per_box, first = job % jobs_per_box * kBins, count = std::min(kBins, cells - first);
      const float* map = src + mi[box] * h * w * c;
      for (int64_t j = 0; j < count; ++j) {
        const int64_t py = (first + j) / r, px = (first + j) % r;
        bin_channels(map, w, c, rows[2 * (box * r + py)], rows[2 * (box * r + py) + 1], cols[2 * (box * r + px)],
                     cols[2 * (box * r + px) + 1], buffer.data() + j * c);
      }
      for (int64_t ch = 0; ch < c; ++ch) {
        float* o = dst + (box * c + ch) * cells + first;
        for (int64_t j = 0; j < count; ++j) o[j] = buffer[static_cast<size_t>(j * c + ch)];
      }
    }
  });
  return out;
}

// The autograd wrapper: the backward pass adds each output gradient to the one map cell that
// held the max, as torchvision's does.
class RoiMaxFunction : public torch::autograd::Function<RoiMaxFunction> {
 public:
  static torch::Tensor forward(torch::autograd::AutogradContext* ctx, const torch::Tensor& maps,
                               const torch::Tensor& boxes, const torch::Tensor& index, int64_t r,
                               double scale) {
    torch::Tensor argmax;
    torch::Tensor out = roi_max_forward(maps, boxes, index, r, scale, argmax);
    ctx->save_for_backward({argmax, index});
    ctx->saved_data["maps_sizes"] = maps.sizes().vec();
    ctx->saved_data["maps_dtype"] = static_cast<int64_t>(maps.scalar_type());
    return out.to(maps.scalar_type());
  }

  static torch::autograd::tensor_list backward(torch::autograd::AutogradContext* ctx,
                                               torch::autograd::tensor_list grads) {
    const auto saved = ctx->get_saved_variables();
    const torch::Tensor& argmax = saved[0];
    const int64_t* mi = saved[1].data_ptr<int64_t>();
    const std::vector<int64_t> sizes = ctx->saved_data["maps_sizes"].toIntVector();
    const auto dtype = static_cast<torch::ScalarType>(ctx->saved_data["maps_dtype"].toInt());
    const torch::Tensor g = grads[0].to(torch::kFloat).contiguous();
    const int64_t k = argmax.size(0), c = argmax.size(1), cells = argmax.size(2) * argmax.size(3);
    const int64_t plane = sizes[2] * sizes[3];
    torch::Tensor grad_maps = torch::zeros(sizes, torch::kFloat);
    float* gm = grad_maps.data_ptr<float>();
    const float* go = g.data_ptr<float>();
    const int32_t* arg = argmax.data_ptr<int32_t>();
    // Channels are independent: parallel over them, serial (deterministic) over boxes.
    at::parallel_for(0, c, 8, [&](int64_t begin, int64_t end) {
      for (int64_t channel = begin; channel < end; ++channel)
        for (int64_t box = 0; box < k; ++box) {
          const int64_t o = (box * c + channel) * cells;
          float* target = gm + (mi[box] * c + channel) * plane;
          for (int64_t j = 0; j < cells; ++j)
            if (arg[o + j] >= 0) target[arg[o + j]] += go[o + j];
        }
    });
    return {grad_maps.to(dtype), torch::Tensor(), torch::Tensor(), torch::Tensor(), torch::Tensor()};
  }
};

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
  if (mode == "max") {
    const torch::Tensor index = (map_index.defined() ? map_index : torch::arange(k, torch::kLong))
                                    .to(torch::kCPU, torch::kLong).contiguous();
    if (torch::GradMode::is_enabled() && maps.requires_grad())
      return RoiMaxFunction::apply(maps, boxes, index, output_size, spatial_scale);
    return roi_max_channels(maps, boxes, index, output_size, spatial_scale).to(maps.scalar_type());
  }
  std::vector<torch::Tensor> parts;
  for (int64_t s = 0; s < k; s += kChunk) {
    const int64_t len = std::min(kChunk, k - s);
    torch::Tensor bx = boxes.narrow(0, s, len);
    torch::Tensor x = map_index.defined() ? maps.index_select(0, map_index.narrow(0, s, len).to(maps.device()))
                                          : maps.narrow(0, s, len);
    parts.push_back(roi_align(x.contiguous(), bx, output_size, spatial_scale));
  }
  return parts.size() == 1 ? parts[0] : torch::cat(parts, 0);
}

}  // namespace toi::model
