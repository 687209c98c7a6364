#pragma once
// Internal to toi_prep: the manifest.json document and the lanes.json codec shared by the
// writer (prepare.cpp) and the reader (cache.cpp). See docs/prepare.md for the layout.
#include <map>
#include <string>

#include <nlohmann/json.hpp>

#include "prep/cache.h"

namespace toi::prep::detail {

constexpr const char* kManifestFormat = "toi-prepared-cache/1";

std::string frame_name(int frame);  // "%010d"
// Relative path of an entry: XXXX/<kind>/%010d.png, or XXXX/lanes.json for kind "lanes".
std::string relative_path(const std::string& drive, const std::string& kind, int frame = 0);

nlohmann::json lanes_to_json(const FrameLanes& lanes);
FrameLanes lanes_from_json(const nlohmann::json& j, const std::string& origin);

// Reads and minimally validates DIR/manifest.json; throws toi::Error naming it.
nlohmann::json read_manifest(const std::string& dir);

// fnv1a of the bytes of each file, combined in order ("" for an empty list); throws when a file
// cannot be read.
std::string hash_files(const std::vector<std::string>& paths);
// The source hash of a manifest entry: hash_files(sources), combined with `salt` when not empty
// (lanes.json: the list of frames, which smoothing and the file's contents depend on).
std::string source_hash(const std::vector<std::string>& sources, const std::string& salt);

// True for the temporaries atomic_write leaves behind when a process is killed mid-write.
bool is_leftover_temporary(const std::string& filename);

}  // namespace toi::prep::detail
