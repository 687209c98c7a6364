#pragma once
// The identity of some tensors' current values, for caches derived from weights (a folded
// BatchNorm, a packed or bf16 copy of a weight): each tensor's data pointer, version counter
// (bumped by every in-place change: an optimiser step, load_state_dict, copy_) and dtype. Equal
// stamps mean the cached derivative is still valid.
#include <torch/torch.h>

#include <cstdint>
#include <initializer_list>
#include <vector>

namespace toi::model {

using TensorStamp = std::vector<int64_t>;

inline TensorStamp tensor_stamp(std::initializer_list<const torch::Tensor*> tensors) {
  TensorStamp stamp;
  stamp.reserve(3 * tensors.size());
  for (const torch::Tensor* t : tensors) {
    if (!t->defined()) {  // e.g. a layer without bias
      stamp.insert(stamp.end(), {0, 0, -1});
      continue;
    }
    stamp.push_back(reinterpret_cast<int64_t>(t->data_ptr()));
    stamp.push_back(t->_version());
    stamp.push_back(static_cast<int64_t>(t->scalar_type()));
  }
  return stamp;
}

}  // namespace toi::model
