#pragma once
// The spatial MHSA's rows from the two streams' ROI features: frame, flow [V, C, R, R] ->
// [R*R, V, 2C] contiguous (frame's channels, then flow's), the cat and the permute that the rows
// need, in one blocked pass. Per object and stream that is a transpose of C x R*R floats; with
// AVX-512 it moves 16 x 16 blocks through registers, 16 cells a job, each cell's row written in
// channel order (paper size: the heads 0.1-0.7 ms faster, docs/inference.md); elsewhere, and for
// what is left past whole blocks, it copies 16 channels at a time along the cells. Pure data
// movement: both paths equal LibTorch's cat(...).flatten(2).permute({2, 0, 1}).contiguous() to
// the bit. Standard library and LibTorch only.
#include <torch/torch.h>

namespace toi::model {

// frame, flow: [V, C, R, R] of one dtype -> [R*R, V, 2C]. Other dtypes than fp32 take LibTorch's ops.
torch::Tensor cells_first(const torch::Tensor& frame, const torch::Tensor& flow);

// The blocked pass without AVX-512, for tests and other CPUs (fp32 only).
torch::Tensor cells_first_portable(const torch::Tensor& frame, const torch::Tensor& flow);

}  // namespace toi::model
