#pragma once
// ROI pooling of backbone maps (paper: "ROI pooling(10)", Girshick's max pooling), without
// torchvision: `max` is a direct CPU kernel with its own backward (argmax per output cell),
// reading each box's map in place. `max` follows torchvision.ops.roi_pool exactly: the box
// is quantised to map cells with round(x * scale), split into R x R bins
// (floor / ceil bin edges, clipped to the map), each bin's max; empty bins are 0.
// `align` is ROI align (aligned = true, 2 x 2 bilinear samples per bin, averaged). `max` without
// gradients pools every channel of a bin at once from a cells-first copy of the maps, to the same
// bits; with gradients it goes plane by plane and keeps each output's argmax for the backward.
#include <torch/torch.h>

#include <string>

namespace toi::model {

// maps: [M, C, h, w]; boxes: [K, 4] x1y1x2y2 in input pixels; map_index: [K] int64 (undefined:
// K == M, box k pools map k); spatial_scale: map cells per input pixel (1/32) -> [K, C, R, R].
torch::Tensor roi_pool(const torch::Tensor& maps, const torch::Tensor& boxes,
                       const torch::Tensor& map_index, int64_t output_size, double spatial_scale,
                       const std::string& mode = "max");

}  // namespace toi::model
