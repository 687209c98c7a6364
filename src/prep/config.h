#pragma once
// Config of preprocessing: optical flow M, semantic maps G, lanes L, all at the model's input size.
#include <string>

#include "core/config_fields.h"

namespace toi::prep {

struct FlowConfig {
  std::string method = "dis";  // dis | farneback | tvl1
  double max_magnitude = 20.0; // HSV value saturates at this flow magnitude (pixels at input size)

  template <class V>
  void visit(V& v) {
    v.choice("method", method, {"dis", "farneback", "tvl1"}, "OpenCV optical flow method");
    v.field("max_magnitude", max_magnitude, "flow magnitude (px) mapped to full HSV value");
  }
};

struct PrepConfig {
  int input_size = 320;        // V, M, G resized to input_size x input_size
  FlowConfig flow;
  std::string lanes = "detect";    // detect | culane:DIR
  std::string semantic = "none";   // none | png:DIR | torchscript:FILE
  int threads = 2;                 // worker threads over frames

  template <class V>
  void visit(V& v) {
    v.field("input_size", input_size, "frames, flow and semantic maps are resized to this square");
    v.section("flow", flow);
    v.field("lanes", lanes, "lane source: detect | culane:DIR");
    v.field("semantic", semantic, "semantic source: none | png:DIR | torchscript:FILE");
    v.field("threads", threads, "worker threads over frames");
  }
};

}  // namespace toi::prep
