#pragma once
// The one oneDNN CPU engine of toi's own primitives (model/packed_linear.cpp, the attention heads
// in model/guidance.cpp). Include from .cpp files only: the public headers stay free of oneDNN.
#include <oneapi/dnnl/dnnl.hpp>

namespace toi::model {

inline dnnl::engine& onednn_engine() {
  static dnnl::engine engine(dnnl::engine::kind::cpu, 0);
  return engine;
}

}  // namespace toi::model
