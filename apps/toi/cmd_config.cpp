// `toi config`: show the resolved config or every settable key.
#include <iostream>

#include "common.h"

namespace toi::app {

void add_config_command(CLI::App& app) {
  auto* cmd = app.add_subcommand("config", "Print the resolved experiment config (YAML) or list every key");
  auto opts = std::make_shared<ConfigOptions>();
  auto keys = std::make_shared<bool>(false);
  opts->add_to(*cmd);
  cmd->add_flag("--keys", *keys, "list every settable key: name, type or choices, default, meaning");
  cmd->callback([opts, keys] {
    if (*keys) {
      for (const auto& k : list_keys()) std::cout << k << "\n";
      return;
    }
    std::cout << to_yaml(opts->resolve());
  });
}

}  // namespace toi::app
