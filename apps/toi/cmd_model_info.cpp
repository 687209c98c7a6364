// `toi model-info`: what a config builds (parameters per module, FLOPs per clip, switches).
#include <ATen/Parallel.h>
#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include <iostream>

#include "common.h"
#include "model/model_info.h"

namespace toi::app {

void add_model_info_command(CLI::App& app) {
  auto* cmd = app.add_subcommand(
      "model-info", "Parameters per module and in total, FLOPs per clip (T = data.clip_length, N objects), switches");
  auto opts = std::make_shared<ConfigOptions>();
  auto json = std::make_shared<bool>(false);
  auto objects = std::make_shared<int>(5);
  opts->add_to(*cmd);
  cmd->add_flag("--json", *json, "print JSON (keys params_total, params_by_module, flops_per_clip, ...)");
  cmd->add_option("--objects", *objects, "N: objects per clip for the FLOP count")->check(CLI::PositiveNumber);
  cmd->callback([opts, json, objects] {
    at::set_num_threads(2);
    const ExperimentConfig config = opts->resolve();
    const model::ModelInfo info = model::describe_model(config.model, config.data.clip_length, *objects);
    if (*json) {
      nlohmann::ordered_json out;
      out["kind"] = config.model.kind;
      out["params_total"] = info.params_total;
      out["params_by_module"] = nlohmann::ordered_json::object();
      for (const auto& [name, n] : info.params_by_module) out["params_by_module"][name] = n;
      out["flops_per_clip"] = info.flops_per_clip;
      out["flops_by_part"] = nlohmann::ordered_json::object();
      for (const auto& [name, f] : info.flops_by_part) out["flops_by_part"][name] = f;
      out["clip_length"] = info.clip_length;
      out["objects"] = info.objects;
      out["switches"] = nlohmann::ordered_json::object();
      for (const auto& [name, on] : info.switches) out["switches"][name] = on;
      std::cout << out.dump(2) << "\n";
      return;
    }
    std::cout << "model.kind: " << config.model.kind << (config.model.image_free ? " (image-free)" : "") << "\n";
    std::cout << fmt::format("{:<22}{:>16}\n", "module", "parameters");
    for (const auto& [name, n] : info.params_by_module) std::cout << fmt::format("{:<22}{:>16}\n", name, n);
    std::cout << fmt::format("{:<22}{:>16}  ({:.2f} M)\n\n", "total", info.params_total, info.params_total / 1e6);
    std::cout << fmt::format("FLOPs per clip (T = {}, N = {}): {:.2f} GFLOP\n", info.clip_length, info.objects,
                             info.flops_per_clip / 1e9);
    for (const auto& [name, f] : info.flops_by_part) std::cout << fmt::format("  {:<20}{:>12.3f} GFLOP\n", name, f / 1e9);
    std::cout << "\nswitches:";
    for (const auto& [name, on] : info.switches) std::cout << " " << name << "=" << (on ? "on" : "off");
    std::cout << "\n";
  });
}

}  // namespace toi::app
