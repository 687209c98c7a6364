#include "prep/cache.h"

#include <cstdio>
#include <filesystem>
#include <set>

#include "core/error.h"
#include "core/fs.h"
#include "core/text.h"
#include "prep/flow.h"
#include "prep/manifest.h"

namespace toi::prep {
namespace detail {

std::string frame_name(int frame) {
  char buf[16];
  std::snprintf(buf, sizeof buf, "%010d", frame);
  return buf;
}

std::string relative_path(const std::string& drive, const std::string& kind, int frame) {
  if (kind == "lanes") return drive + "/lanes.json";
  return drive + "/" + kind + "/" + frame_name(frame) + ".png";
}

nlohmann::json lanes_to_json(const FrameLanes& lanes) {
  nlohmann::json polylines = nlohmann::json::array();
  for (const auto& lane : lanes.polylines) {
    nlohmann::json pts = nlohmann::json::array();
    for (const auto& p : lane) pts.push_back({p.x, p.y});
    polylines.push_back(pts);
  }
  return {{"points", lanes.points}, {"valid", lanes.valid}, {"polylines", polylines}};
}

FrameLanes lanes_from_json(const nlohmann::json& j, const std::string& origin) {
  FrameLanes out;
  try {
    const auto& pts = j.at("points");
    const auto& valid = j.at("valid");
    if (pts.size() != size_t(kLaneValues) || valid.size() != size_t(kMaxLanes))
      throw Error(origin, 0, "lanes entry must have 80 points and 4 valid flags");
    for (int i = 0; i < kLaneValues; ++i) out.points[i] = pts[i].get<float>();
    for (int i = 0; i < kMaxLanes; ++i) out.valid[i] = valid[i].get<bool>();
    for (const auto& lane : j.at("polylines")) {
      std::vector<cv::Point2f> p;
      for (const auto& xy : lane) p.emplace_back(xy.at(0).get<float>(), xy.at(1).get<float>());
      out.polylines.push_back(p);
    }
  } catch (const nlohmann::json::exception& e) {
    throw Error(origin, 0, std::string("malformed lanes entry: ") + e.what());
  }
  return out;
}

nlohmann::json read_manifest(const std::string& dir) {
  const std::string path = dir + "/manifest.json";
  if (!file_exists(path)) throw Error(path, 0, "not a prepared cache (no manifest.json; run `toi prepare`)");
  nlohmann::json m;
  try {
    m = nlohmann::json::parse(read_file(path));
  } catch (const nlohmann::json::exception& e) {
    throw Error(path, 0, std::string("malformed manifest: ") + e.what());
  }
  if (!m.is_object() || m.value("format", nlohmann::json()) != kManifestFormat || !m.contains("run") ||
      !m.contains("drives") || !m.contains("files"))
    throw Error(path, 0, std::string("not a manifest of format ") + kManifestFormat);
  return m;
}

std::string hash_files(const std::vector<std::string>& paths) {
  std::string combined;
  for (const auto& p : paths) combined += fnv1a_hex(read_file(p));
  return paths.size() == 1 ? combined : fnv1a_hex(combined);
}

std::string source_hash(const std::vector<std::string>& sources, const std::string& salt) {
  const std::string h = hash_files(sources);
  return salt.empty() ? h : fnv1a_hex(h + "|" + salt);
}

bool is_leftover_temporary(const std::string& filename) {
  return filename.find(".tmp.") != std::string::npos;
}

}  // namespace detail

using detail::relative_path;

namespace {
// A frame number used as a JSON key ("12"); toi::Error naming `origin` otherwise.
int parse_frame_key(const std::string& key, const std::string& origin) {
  long v = parse_int(key, origin, 0, "frame key");
  if (v < 0 || v > 1000000000L) throw Error(origin, 0, "expected a frame number as key, got '" + key + "'");
  return static_cast<int>(v);
}
}  // namespace

PreparedCache PreparedCache::open(const std::string& dir) {
  const auto m = detail::read_manifest(dir);
  const std::string origin = dir + "/manifest.json";
  PreparedCache cache;
  cache.dir_ = dir;
  try {
    const auto& run = m.at("run");
    cache.info_.toi_version = m.at("toi_version").get<std::string>();
    cache.info_.input_size = run.at("input_size").get<int>();
    cache.info_.flow_method = run.at("flow").at("method").get<std::string>();
    cache.info_.semantic_source = run.at("semantic").get<std::string>();
    cache.info_.lanes_source = run.at("lanes").get<std::string>();
    cache.info_.raw_dir = run.at("raw_dir").get<std::string>();
    cache.info_.annotations_dir = run.at("annotations_dir").get<std::string>();
    for (const auto& [rel, entry] : m.at("files").items()) cache.hashes_[rel] = entry.at("hash").get<std::string>();
    for (const auto& [drive, d] : m.at("drives").items()) {
      cache.frames_[drive] = d.at("frames").get<std::vector<int>>();
      cache.semantic_frames_[drive] = d.at("annotated").get<std::vector<int>>();
      const std::string lanes_path = dir + "/" + relative_path(drive, "lanes");
      if (!file_exists(lanes_path)) continue;  // reported by check_cache(); lanes() throws
      nlohmann::json lj;
      try {
        lj = nlohmann::json::parse(cache.verified_bytes(relative_path(drive, "lanes")));
      } catch (const nlohmann::json::exception& e) {
        throw Error(lanes_path, 0, std::string("malformed lanes file: ") + e.what());
      }
      for (const auto& [frame, entry] : lj.at("frames").items())
        cache.lanes_[drive][parse_frame_key(frame, lanes_path)] = detail::lanes_from_json(entry, lanes_path);
    }
  } catch (const nlohmann::json::exception& e) {
    throw Error(origin, 0, std::string("malformed manifest: ") + e.what());
  }
  return cache;
}

std::vector<std::string> PreparedCache::drives() const {
  std::vector<std::string> out;
  for (const auto& [d, f] : frames_) out.push_back(d);
  return out;
}

std::vector<int> PreparedCache::frames(const std::string& drive) const {
  auto it = frames_.find(drive);
  return it == frames_.end() ? std::vector<int>{} : it->second;
}

bool PreparedCache::has_frame(const std::string& drive, int frame) const {
  auto it = frames_.find(drive);
  return it != frames_.end() && std::binary_search(it->second.begin(), it->second.end(), frame);
}

std::string PreparedCache::path(const std::string& drive, const std::string& kind, int frame) const {
  return dir_ + "/" + relative_path(drive, kind, frame);
}

std::string PreparedCache::verified_bytes(const std::string& rel) const {
  const std::string p = dir_ + "/" + rel;
  auto it = hashes_.find(rel);
  if (it == hashes_.end())
    throw Error(p, 0, "not recorded in manifest.json (an interrupted `toi prepare`? run it again; see toi prepare --check)");
  std::string bytes = read_file(p);
  if (fnv1a_hex(bytes) != it->second)
    throw Error(p, 0, "content hash " + fnv1a_hex(bytes) + " differs from the manifest's " + it->second +
                          " (the file is truncated or corrupt; run `toi prepare` again to recompute it)");
  return bytes;
}

cv::Mat PreparedCache::verified_png(const std::string& rel) const {
  return decode_rgb(verified_bytes(rel), dir_ + "/" + rel);
}

namespace {
Error not_prepared(const std::string& path, const std::string& drive, int frame, const char* what) {
  return Error(path, 0, std::string(what) + " of drive " + drive + " frame " + std::to_string(frame) +
                            " is not in the cache (frames a clip needs are prepared; see toi prepare --check)");
}
}  // namespace

cv::Mat PreparedCache::rgb(const std::string& drive, int frame) const {
  const std::string p = path(drive, "rgb", frame);
  if (!has_frame(drive, frame)) throw not_prepared(p, drive, frame, "rgb");
  return verified_png(relative_path(drive, "rgb", frame));
}

cv::Mat PreparedCache::flow(const std::string& drive, int frame) const {
  const std::string p = path(drive, "flow", frame);
  if (!has_frame(drive, frame)) throw not_prepared(p, drive, frame, "flow");
  return verified_png(relative_path(drive, "flow", frame));
}

cv::Mat PreparedCache::semantic(const std::string& drive, int frame) const {
  const std::string p = path(drive, "semantic", frame);
  if (!has_semantic())
    throw Error(dir_ + "/manifest.json", 0,
                "the cache was prepared with --semantic none (no semantic maps; disable "
                "model.use_semantics or prepare again with png:DIR or torchscript:FILE)");
  auto it = semantic_frames_.find(drive);
  if (it == semantic_frames_.end() || !std::binary_search(it->second.begin(), it->second.end(), frame))
    throw not_prepared(p, drive, frame, "semantic map (annotated frames only)");
  return verified_png(relative_path(drive, "semantic", frame));
}

const FrameLanes& PreparedCache::lanes(const std::string& drive, int frame) const {
  auto d = lanes_.find(drive);
  if (d != lanes_.end()) {
    auto f = d->second.find(frame);
    if (f != d->second.end()) return f->second;
  }
  throw not_prepared(dir_ + "/" + relative_path(drive, "lanes"), drive, frame, "lanes");
}

namespace {
std::vector<CacheProblem> check_cache_unguarded(const std::string& dir) {
  std::vector<CacheProblem> problems;
  const auto m = detail::read_manifest(dir);
  const auto& files = m.at("files");
  const auto& params = m.at("params");
  for (const auto& [rel, entry] : files.items()) {
    const std::string p = dir + "/" + rel;
    if (!file_exists(p)) {
      problems.push_back({rel, "missing"});
      continue;
    }
    if (fnv1a_hex(read_file(p)) != entry.at("hash").get<std::string>()) {
      problems.push_back({rel, "stale (content hash differs from the manifest)"});
      continue;
    }
    const std::string kind = entry.at("kind").get<std::string>();
    if (!params.contains(kind) || params.at(kind) != entry.at("params"))
      problems.push_back({rel, "stale (made with other " + kind + " parameters than the run)"});
    std::vector<std::string> sources = entry.at("sources").get<std::vector<std::string>>();
    bool all_present = !sources.empty();
    for (const auto& s : sources) all_present = all_present && file_exists(s);
    if (all_present && detail::source_hash(sources, entry.value("salt", "")) !=
                           entry.at("source_hash").get<std::string>())
      problems.push_back({rel, "stale (its source files changed since it was made)"});
  }
  const bool semantic = m.at("run").at("semantic").get<std::string>() != "none";
  for (const auto& [drive, d] : m.at("drives").items()) {
    for (int f : d.at("frames").get<std::vector<int>>())
      for (const char* kind : {"rgb", "flow"})
        if (!files.contains(relative_path(drive, kind, f)))
          problems.push_back({relative_path(drive, kind, f), "not in manifest (never prepared)"});
    if (semantic)
      for (int f : d.at("annotated").get<std::vector<int>>())
        if (!files.contains(relative_path(drive, "semantic", f)))
          problems.push_back({relative_path(drive, "semantic", f), "not in manifest (never prepared)"});
    if (!files.contains(relative_path(drive, "lanes")))
      problems.push_back({relative_path(drive, "lanes"), "not in manifest (never prepared)"});
  }
  for (const auto& e : std::filesystem::recursive_directory_iterator(dir))
    if (e.is_regular_file() && detail::is_leftover_temporary(e.path().filename().string()))
      problems.push_back({std::filesystem::relative(e.path(), dir).string(),
                          "leftover temporary of an interrupted write (removed by the next run)"});
  if (!m.value("complete", false))
    problems.push_back({"manifest.json", "incomplete run (interrupted or failed; run toi prepare again to resume)"});
  return problems;
}
}  // namespace

std::vector<CacheProblem> check_cache(const std::string& dir) {
  try {
    return check_cache_unguarded(dir);
  } catch (const nlohmann::json::exception& e) {  // a manifest entry of the wrong shape
    throw Error(dir + "/manifest.json", 0, std::string("malformed manifest: ") + e.what());
  }
}

}  // namespace toi::prep
