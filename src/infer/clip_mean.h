#pragma once
// The heads' ROI means from a stream's cache (StreamingEstimator::gather_features): each object's
// T cached rows averaged value by value, summed in t order and divided by T as ATen's add_ then
// div would, so that the stream equals the clip to the bit in fp32. At paper size, N = 10, that
// is 2 streams x 160 rows of 51,200 values a new frame (33 MB in bf16, 66 MB in fp32).
//
// With AVX-512 each 32 values of the output are summed in two registers over the T rows and
// written once; elsewhere an accumulator row takes each input row in turn (the compiler's
// clones for AVX2). Both paths give the same bits. Standard library and LibTorch's thread pool.
#include <cstdint>
#include <vector>

namespace toi::infer {

// The value type of the cached rows.
enum class RowType { kFp32, kBf16 };  // bf16: uint16_t holding the high half of an fp32

// rows [n * T] (object o's rows at o * T .. o * T + T - 1, each d contiguous values of `type`)
// -> out [n, d] fp32, the objects split over LibTorch's threads.
void mean_over_t(const std::vector<const void*>& rows, int64_t n, int T, int64_t d, RowType type, float* out);

// The same without AVX-512, for tests and other CPUs.
void mean_over_t_portable(const std::vector<const void*>& rows, int64_t n, int T, int64_t d, RowType type,
                          float* out);

}  // namespace toi::infer
