#include "data/dataset.h"

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <regex>

#include "core/error.h"
#include "core/text.h"
#include "data/parsers.h"

namespace toi::data {
namespace fs = std::filesystem;

namespace {

bool is_dir(const fs::path& p) {
  std::error_code ec;
  return fs::is_directory(p, ec);
}

// Frames %010d.png of image_02/data: their count, refusing gaps.
int count_frames(const fs::path& dir) {
  static const std::regex kName("([0-9]{10})\\.png");
  std::vector<int> frames;
  for (const auto& entry : fs::directory_iterator(dir)) {
    std::smatch m;
    const std::string name = entry.path().filename().string();
    if (std::regex_match(name, m, kName)) frames.push_back(std::stoi(m[1].str()));
  }
  std::sort(frames.begin(), frames.end());
  for (size_t i = 0; i < frames.size(); ++i) {
    if (frames[i] != static_cast<int>(i)) {
      char name[32];
      std::snprintf(name, sizeof name, "%010zu.png", i);
      throw Error((dir / name).string(), 0,
                  "expected frames numbered 0.." + std::to_string(frames.size() - 1) +
                      " without gaps; this one is missing");
    }
  }
  return static_cast<int>(frames.size());
}

// Sorts rows by (frame, obj_id).
void sort_rows(std::vector<AnnotationRow>& rows) {
  std::sort(rows.begin(), rows.end(), [](const AnnotationRow& a, const AnnotationRow& b) {
    return a.frame != b.frame ? a.frame < b.frame : a.obj_id < b.obj_id;
  });
}

// Attaches the KITTI raw folder of `drive` (when found): frame count and image size from
// image_02/data, yaw rates from oxts/data. Checks that every annotated frame has an image and
// a yaw rate.
void attach_raw(Drive& drive, const std::string& raw_root) {
  drive.raw_dir = find_raw_drive_dir(raw_root, drive.id);
  const int annotated_end = drive.rows.empty() ? 0 : drive.rows.back().frame + 1;
  drive.num_frames = annotated_end;
  if (drive.raw_dir.empty()) return;

  const fs::path images = fs::path(drive.raw_dir) / "image_02" / "data";
  if (is_dir(images)) {
    drive.num_frames = count_frames(images);
    if (drive.num_frames > 0) {
      auto [w, h] = read_png_size(drive.image_path(0));
      drive.image_width = w;
      drive.image_height = h;
    }
    for (const auto& r : drive.rows) {
      if (r.frame >= drive.num_frames) {
        throw Error(drive.annotation_file, 0,
                    "annotated frame " + std::to_string(r.frame) + " has no image: " +
                        images.string() + " holds " + std::to_string(drive.num_frames) +
                        " frames (expected the complete synced drive)");
      }
    }
  }
  if (is_dir(fs::path(drive.raw_dir) / "oxts" / "data")) {
    auto records = read_oxts_folder(drive.raw_dir);
    if (static_cast<int>(records.size()) < drive.num_frames) {
      throw Error((fs::path(drive.raw_dir) / "oxts" / "data").string(), 0,
                  "expected an OXTS record per frame (" + std::to_string(drive.num_frames) +
                      "), found " + std::to_string(records.size()));
    }
    drive.yaw_rate_deg_s.clear();
    drive.forward_speed_m_s.clear();
    for (const auto& rec : records) {
      drive.yaw_rate_deg_s.push_back(rec.yaw_rate_deg_s());
      drive.forward_speed_m_s.push_back(rec.forward_speed());
    }
  }
}

// Boxes of one track, sorted by frame.
using Track = std::vector<std::pair<int, Box>>;

// Every track of a drive by obj_id, holding only the boxes the degenerate policy lets through
// as observations (skip: boxes smaller than min_box_px are no observation).
std::map<int, Track> index_tracks(const Drive& drive, const DataConfig& config) {
  const bool skip = config.degenerate == "skip";
  std::map<int, Track> tracks;
  for (const auto& r : drive.rows) {
    if (skip && too_small(r.box, config.min_box_px)) continue;
    tracks[r.obj_id].emplace_back(r.frame, r.box);
  }
  for (auto& [id, track] : tracks) {
    std::sort(track.begin(), track.end(),
              [](const auto& a, const auto& b) { return a.first < b.first; });
  }
  return tracks;
}

// The track's box nearest in time to `frame` (ties: the earlier frame); `observed` when the
// track has a box at exactly that frame. `track` is non-empty.
const Box& nearest_box(const Track& track, int frame, bool* observed) {
  auto it = std::lower_bound(track.begin(), track.end(), frame,
                             [](const std::pair<int, Box>& e, int f) { return e.first < f; });
  *observed = it != track.end() && it->first == frame;
  if (*observed || it == track.begin()) return it->second;  // exact, or every box is later
  if (it == track.end()) return track.back().second;        // every box is earlier
  auto before = std::prev(it);
  return (frame - before->first <= it->first - frame ? before : it)->second;
}

void validate(const Drive& drive, int end_frame, const DataConfig& config) {
  if (config.clip_length < 1)
    throw Error("data.clip_length: expected at least 1, got " + std::to_string(config.clip_length));
  if (!(config.min_box_px > 0))
    throw Error("data.min_box_px: expected a positive size, got " + std::to_string(config.min_box_px));
  if (config.degenerate != "clamp" && config.degenerate != "skip")
    throw Error("data.degenerate: expected clamp or skip, got '" + config.degenerate + "'");
  if (end_frame < 0 || end_frame >= drive.num_frames) {
    throw Error(drive.annotation_file, 0,
                "clip end frame " + std::to_string(end_frame) + " is outside the drive (0.." +
                    std::to_string(drive.num_frames - 1) + ")");
  }
}

Clip build_clip_indexed(const Drive& drive, int end_frame, const DataConfig& config,
                        const std::map<int, Track>& tracks) {
  validate(drive, end_frame, config);
  const int T = config.clip_length;
  Clip clip;
  clip.drive_id = drive.id;
  clip.end_frame = end_frame;
  clip.weight = drive.weight;
  for (int t = 0; t < T; ++t) clip.frames.push_back(std::max(0, end_frame - (T - 1) + t));
  if (!drive.yaw_rate_deg_s.empty()) {
    const int first = clip.frames.front();
    if (first >= static_cast<int>(drive.yaw_rate_deg_s.size())) {
      throw Error(drive.raw_dir, 0, "no yaw rate for frame " + std::to_string(first));
    }
    clip.yaw_rate_deg_s = drive.yaw_rate_deg_s[first];
  }

  const auto lo = std::lower_bound(drive.rows.begin(), drive.rows.end(), end_frame,
                                   [](const AnnotationRow& r, int f) { return r.frame < f; });
  const auto hi = std::upper_bound(lo, drive.rows.end(), end_frame,
                                   [](int f, const AnnotationRow& r) { return f < r.frame; });
  if (lo == hi) {
    throw Error(drive.annotation_file, 0,
                "expected clips to end at an annotated frame; frame " + std::to_string(end_frame) +
                    " has no objects");
  }
  const bool clamp = config.degenerate == "clamp";
  for (auto row = lo; row != hi; ++row) {
    auto track = tracks.find(row->obj_id);
    // Skip policy: an object whose last-frame box is degenerate is dropped (and counted).
    if (!clamp && too_small(row->box, config.min_box_px)) {
      ++clip.skipped_degenerate;
      continue;
    }
    ClipObject obj;
    obj.obj_id = row->obj_id;
    obj.label = row->label;
    for (int f : clip.frames) {
      bool observed = false;
      Box box = nearest_box(track->second, f, &observed);
      if (clamp && too_small(box, config.min_box_px)) {
        box = clamp_box(box, config.min_box_px);
        obj.clamped = true;
      }
      obj.boxes.push_back(box);
      obj.observed.push_back(observed);
    }
    clip.objects.push_back(std::move(obj));
  }
  return clip;
}

}  // namespace

bool too_small(const Box& box, double min_box_px) {
  return box.width() < min_box_px || box.height() < min_box_px;
}

Box clamp_box(const Box& box, double min_box_px) {
  Box out = box;
  const float m = static_cast<float>(min_box_px);
  if (out.width() < m) {
    const float c = 0.5f * (box.x1 + box.x2);
    out.x1 = c - 0.5f * m;
    out.x2 = c + 0.5f * m;
  }
  if (out.height() < m) {
    const float c = 0.5f * (box.y1 + box.y2);
    out.y1 = c - 0.5f * m;
    out.y2 = c + 0.5f * m;
  }
  return out;
}

std::pair<int, int> read_png_size(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error(path, 0, "cannot open PNG file");
  unsigned char b[24] = {};
  in.read(reinterpret_cast<char*>(b), sizeof b);
  static const unsigned char kSignature[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
  if (in.gcount() != static_cast<std::streamsize>(sizeof b) ||
      !std::equal(kSignature, kSignature + 8, b) || std::string(b + 12, b + 16) != "IHDR") {
    throw Error(path, 0, "expected a PNG file (signature then an IHDR chunk)");
  }
  auto be32 = [](const unsigned char* p) {
    return (uint32_t(p[0]) << 24) | (uint32_t(p[1]) << 16) | (uint32_t(p[2]) << 8) | uint32_t(p[3]);
  };
  const uint32_t w = be32(b + 16), h = be32(b + 20);
  if (w == 0 || h == 0 || w > (1u << 20) || h > (1u << 20))
    throw Error(path, 0, "PNG IHDR holds an invalid size " + std::to_string(w) + "x" + std::to_string(h));
  return {static_cast<int>(w), static_cast<int>(h)};
}

std::string find_raw_drive_dir(const std::string& raw_root, const std::string& drive_id) {
  if (raw_root.empty()) return "";
  if (!is_dir(raw_root)) throw Error(raw_root, 0, "expected a KITTI raw folder (holding 2011_09_26/...)");
  const std::string suffix = "_drive_" + drive_id + "_sync";
  // The TOI and Ohn-Bar drives are all of 2011_09_26: look there first.
  const fs::path preferred = fs::path(raw_root) / "2011_09_26" / ("2011_09_26" + suffix);
  if (is_dir(preferred)) return preferred.string();
  static const std::regex kDate("[0-9]{4}_[0-9]{2}_[0-9]{2}");
  std::vector<std::string> found;
  for (const auto& entry : fs::directory_iterator(raw_root)) {
    const std::string name = entry.path().filename().string();
    if (!entry.is_directory() || !std::regex_match(name, kDate)) continue;
    const fs::path candidate = entry.path() / (name + suffix);
    if (is_dir(candidate)) found.push_back(candidate.string());
  }
  std::sort(found.begin(), found.end());
  if (found.size() > 1) {
    throw Error(raw_root, 0,
                "drive " + drive_id + " is ambiguous: found " + found[0] + " and " + found[1]);
  }
  return found.empty() ? "" : found[0];
}

// data.drives: keep only the listed drives (all when the list is empty); a listed drive the
// folder does not hold is an error.
static std::vector<Drive> only_listed(std::vector<Drive> drives, const std::vector<std::string>& listed,
                               const std::string& annotations_dir) {
  if (listed.empty()) return drives;
  for (const auto& id : listed)
    if (std::none_of(drives.begin(), drives.end(), [&](const Drive& d) { return d.id == id; }))
      throw Error(annotations_dir, 0, "data.drives names drive '" + id + "', which the folder does not hold");
  std::vector<Drive> kept;
  for (auto& d : drives)
    if (std::find(listed.begin(), listed.end(), d.id) != listed.end()) kept.push_back(std::move(d));
  return kept;
}

std::vector<Drive> load_drives(const std::string& annotations_dir, const std::string& raw_root,
                               const DataConfig& config) {
  if (!is_dir(annotations_dir)) throw Error(annotations_dir, 0, "expected an annotation folder");
  std::vector<Drive> drives;
  if (config.format == "toi") {
    static const std::regex kName("([0-9]+)\\.txt");
    std::vector<std::pair<std::string, std::string>> files;  // (id, path)
    for (const auto& entry : fs::directory_iterator(annotations_dir)) {
      std::smatch m;
      const std::string name = entry.path().filename().string();
      if (entry.is_regular_file() && std::regex_match(name, m, kName))
        files.emplace_back(m[1].str(), entry.path().string());
    }
    if (files.empty())
      throw Error(annotations_dir, 0, "expected TOI annotation files XXXX.txt, found none");
    std::sort(files.begin(), files.end());
    for (const auto& [id, path] : files) {
      Drive d;
      d.id = id;
      d.annotation_file = path;
      d.rows = parse_toi(read_file(path), path);
      drives.push_back(std::move(d));
    }
  } else if (config.format == "ohnbar") {
    const OhnBarMerge merge = ohnbar_merge_from_name(config.ohnbar_merge);
    for (const auto& id : list_ohnbar_drives(annotations_dir)) {
      Drive d;
      d.id = id;
      d.annotation_file = annotations_dir + "/S*/2011_09_26_drive_" + id + "_sync*.txt";
      d.rows = read_ohnbar_drive(annotations_dir, id, config.ohnbar_important_rank, nullptr, merge);
      drives.push_back(std::move(d));
    }
    if (drives.empty())
      throw Error(annotations_dir, 0, "expected Ohn-Bar files S*/2011_09_26_drive_XXXX_sync*.txt, found none");
  } else {
    throw Error("data.format: expected toi or ohnbar, got '" + config.format + "'");
  }
  drives = only_listed(std::move(drives), config.drives, annotations_dir);
  for (auto& d : drives) {
    sort_rows(d.rows);
    attach_raw(d, raw_root);
  }
  return drives;
}

namespace {

// The drives of one data.sources entry (k: its index, for errors), renamed and weighted.
std::vector<Drive> load_source(const SourceConfig& source, size_t k, const std::string& raw_root,
                               const DataConfig& config) {
  const std::string entry = "data.sources[" + std::to_string(k) + "]";
  if (source.dir.empty()) throw Error(entry + ": expected a folder (dir)");
  if (!is_dir(source.dir))
    throw Error(source.dir, 0, entry + ": expected an annotation folder; it does not exist (give it with --set " +
                                   entry + ".dir=DIR, or train without the sources: --set data.sources=)");
  if (!(source.weight > 0)) throw Error(entry + ": expected a weight > 0, got " + std::to_string(source.weight));
  DataConfig own = config;
  own.format = source.format;
  own.ohnbar_merge = source.ohnbar_merge;
  own.ohnbar_important_rank = source.ohnbar_important_rank;
  own.drives.clear();
  own.sources.clear();
  const std::string prefix = source.prefix.empty() ? source.format + "-" : source.prefix;
  std::vector<Drive> drives = load_drives(source.dir, raw_root, own);
  for (auto& d : drives) {
    d.id = prefix + d.id;
    d.source = prefix;
    d.weight = source.weight;
  }
  return drives;
}

}  // namespace

std::vector<Drive> load_sources(const std::string& annotations_dir, const std::string& raw_root,
                                const DataConfig& config) {
  std::vector<Drive> drives = load_drives(annotations_dir, raw_root, config);
  std::map<std::string, std::string> folder_of;  // drive id -> the folder it came from
  for (const auto& d : drives) folder_of[d.id] = annotations_dir;
  for (size_t k = 0; k < config.sources.size(); ++k) {
    for (auto& d : load_source(config.sources[k], k, raw_root, config)) {
      auto [it, fresh] = folder_of.emplace(d.id, config.sources[k].dir);
      if (!fresh)
        throw Error(config.sources[k].dir, 0,
                    "data.sources[" + std::to_string(k) + "]: drive id '" + d.id + "' is also a drive of " +
                        it->second + " (give the entry its own prefix)");
      drives.push_back(std::move(d));
    }
  }
  std::sort(drives.begin(), drives.end(), [](const Drive& a, const Drive& b) { return a.id < b.id; });
  return drives;
}

Clip build_clip(const Drive& drive, int end_frame, const DataConfig& config) {
  return build_clip_indexed(drive, end_frame, config, index_tracks(drive, config));
}

std::vector<Clip> build_clips(const Drive& drive, const DataConfig& config) {
  const auto tracks = index_tracks(drive, config);
  std::vector<Clip> clips;
  for (int frame : drive.annotated_frames())
    clips.push_back(build_clip_indexed(drive, frame, config, tracks));
  return clips;
}

}  // namespace toi::data
