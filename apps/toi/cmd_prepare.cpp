// `toi prepare`: optical flow, semantic maps and lanes for every frame clips need, cached and
// resumable (docs/prepare.md); `toi prepare --check CACHE` verifies a cache; `--shard I/N`
// prepares a share of the drives and `--merge SHARD...` joins the shards into one cache.
#include <iostream>
#include <tuple>

#include "common.h"
#include "core/error.h"
#include "core/fs.h"
#include "prep/cache.h"
#include "prep/prepare.h"
#include "prep/torchscript_segmenter.h"

namespace toi::app {

void add_prepare_command(CLI::App& app) {
  auto* cmd = app.add_subcommand(
      "prepare", "Prepare model inputs (RGB, optical flow, semantic maps, lanes) into a cache");
  auto config = std::make_shared<ConfigOptions>();
  auto data = std::make_shared<DataOptions>();
  auto out = std::make_shared<std::string>();
  auto check = std::make_shared<std::string>();
  auto lanes = std::make_shared<std::string>();
  auto semantic = std::make_shared<std::string>();
  auto quiet = std::make_shared<bool>(false);
  auto shard = std::make_shared<std::string>();
  auto merge = std::make_shared<std::vector<std::string>>();
  config->add_to(*cmd);
  data->add_to(*cmd, false);
  cmd->add_option("--out", *out, "cache folder to write (created; re-runs skip what is valid)");
  cmd->add_option("--check", *check, "verify this cache and list missing or stale entries (exit 1 if any)")
      ->check(CLI::ExistingDirectory);
  cmd->add_option("--lanes", *lanes, "lane source: detect | culane:DIR (default: prep.lanes)");
  cmd->add_option("--semantic", *semantic,
                  "semantic source: png:DIR | torchscript:FILE | none (default: prep.semantic)");
  cmd->add_flag("--quiet", *quiet, "no progress bar");
  cmd->add_option("--shard", *shard,
                  "prepare only share I of N of the drives (positions I, I+N, ... of the drives "
                  "with images) into --out; join the N shard folders with --merge")
      ->type_name("I/N");
  cmd->add_option("--merge", *merge,
                  "join the caches of `--shard 0/N` .. `--shard N-1/N` (same settings) into --out: "
                  "the cache one unsharded run makes")
      ->check(CLI::ExistingDirectory)
      ->type_name("SHARD_DIR ...");
  cmd->callback([=] {
    if (!check->empty()) {
      const auto problems = prep::check_cache(*check);
      for (const auto& p : problems) std::cout << p.path << ": " << p.problem << "\n";
      if (!problems.empty()) {
        std::cout << problems.size() << " problem(s) in " << *check << "\n";
        throw CLI::RuntimeError(1);
      }
      std::cout << *check << ": every entry present and valid\n";
      return;
    }
    if (!merge->empty()) {
      if (out->empty()) throw CLI::ValidationError("prepare", "--merge needs --out CACHE");
      const auto s = prep::merge_caches(*merge, *out);
      std::cout << "merged " << merge->size() << " shards (" << s.frames << " frames, " << s.computed
                << " files) into " << *out << "\n";
      return;
    }
    if (out->empty() || data->annotations_dir.empty() || data->raw_dir.empty())
      throw CLI::ValidationError("prepare", "--raw, --annotations and --out are required (or --check CACHE)");
    ExperimentConfig resolved = config->resolve();
    data->apply(resolved);
    if (!lanes->empty()) resolved.prep.lanes = *lanes;
    if (!semantic->empty()) resolved.prep.semantic = *semantic;
    prep::PrepareHooks hooks;
    hooks.progress = !*quiet;
    const int size = resolved.prep.segmenter_size;
    hooks.make_segmenter = [size](const std::string& file, int threads) {
      return prep::make_torchscript_segmenter(file, threads, size);
    };
    make_dirs(*out);
    write_resolved_config(resolved, *out);
    prep::PrepareRequest request{data->raw_dir, data->annotations_dir, *out};
    if (!shard->empty()) std::tie(request.shard_index, request.shard_count) = prep::parse_shard(*shard);
    const auto s = prep::prepare(request, resolved.prep, resolved.data, hooks);
    std::cout << "prepared " << s.frames << " frames into " << *out << ": " << s.computed
              << " files computed, " << s.skipped << " already valid\n";
  });
}

}  // namespace toi::app
