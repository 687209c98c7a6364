#include "train/run_data.h"

#include <algorithm>
#include <map>
#include <set>

#include "core/error.h"
#include "data/dataset.h"

namespace toi::train {

std::vector<data::Clip> clips_of(const std::vector<data::Drive>& drives,
                                 const std::vector<data::ClipKey>& keys,
                                 const data::DataConfig& config, int64_t* empty) {
  std::map<std::string, const data::Drive*> by_id;
  for (const auto& d : drives) by_id[d.id] = &d;
  // Clips of one drive are built together (build_clips indexes the drive's tracks once).
  std::map<std::string, std::map<int, data::Clip>> built;
  std::vector<data::Clip> out;
  for (const auto& [drive_id, frame] : keys) {
    auto it = by_id.find(drive_id);
    if (it == by_id.end())
      throw Error("split", 0, "clip " + drive_id + "@" + std::to_string(frame) +
                                  " names a drive that was not loaded");
    auto& clips = built[drive_id];
    if (clips.empty())
      for (auto& c : data::build_clips(*it->second, config)) clips.emplace(c.end_frame, std::move(c));
    auto c = clips.find(frame);
    if (c == clips.end())
      throw Error(it->second->annotation_file, 0,
                  "clip key " + drive_id + "@" + std::to_string(frame) +
                      " is not an annotated frame of the drive");
    if (c->second.objects.empty()) {
      if (empty) ++*empty;
      continue;
    }
    out.push_back(c->second);
  }
  return out;
}

RunData load_run_data(const ExperimentConfig& config, const DataSources& sources,
                      const std::string& split_file) {
  RunData run;
  run.drives = data::load_sources(sources.annotations_dir, sources.raw_dir, config.data);
  if (run.drives.empty())
    throw Error(sources.annotations_dir, 0, "no drives found (expected annotation files)");
  data::DataConfig data_config = config.data;
  if (!split_file.empty()) data_config.split_file = split_file;
  run.split = data::resolve_split(run.drives, data_config);
  run.train_clips = clips_of(run.drives, run.split.train, config.data, &run.empty_clips);
  run.test_clips = clips_of(run.drives, run.split.test, config.data, &run.empty_clips);
  if (!sources.cache_dir.empty())
    run.cache = std::make_unique<prep::PreparedCache>(prep::PreparedCache::open(sources.cache_dir));
  return run;
}

std::string drives_text(const std::vector<data::Drive>& drives) {
  const auto extra = std::count_if(drives.begin(), drives.end(), [](const data::Drive& d) { return d.train_only(); });
  std::string text = std::to_string(static_cast<long>(drives.size()) - extra) + " drives";
  if (extra > 0) text += " + " + std::to_string(extra) + " of data.sources (training only)";
  return text;
}

std::vector<const data::Clip*> pointers(const std::vector<data::Clip>& clips) {
  std::vector<const data::Clip*> out;
  out.reserve(clips.size());
  for (const auto& c : clips) out.push_back(&c);
  return out;
}

std::vector<std::string> drives_of(const std::vector<data::ClipKey>& keys) {
  std::set<std::string> ids;
  for (const auto& k : keys) ids.insert(k.first);
  return {ids.begin(), ids.end()};
}

}  // namespace toi::train
