#pragma once
// How a module's config struct lists its fields, once, for YAML reading/writing and
// `--set section.key=value` overrides (implemented in src/config, the only YAML code):
//
//   struct GateConfig {
//     std::string mode = "ste";  // hard | ste | soft
//     double alpha = 0.001;      // p_c when the gate closes
//     template <class V> void visit(V& v) {
//       v.choice("mode", mode, {"hard", "ste", "soft"}, "interaction weighting gate");
//       v.field("alpha", alpha, "p_c when p >= 0.5");
//       // v.section("sub", sub_struct);  for nested structs
//     }
//   };
//
// Supported field types: bool, int, int64_t, float, double, std::string,
// std::vector<std::string>, std::vector<double>; and lists of structs with their own visit()
// (`v.list("sources", sources, help)`: a YAML list of mappings; `--set a.b[K].key=value` sets
// one element's field, K = the list's size appends one, `--set a.b=` clears the list).
// A module never reads YAML itself.
#include <string>
#include <vector>

namespace toi {
using Choices = std::vector<std::string>;
}  // namespace toi
