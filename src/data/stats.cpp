#include "data/stats.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <set>
#include <sstream>

namespace toi::data {
namespace {

void add(DatasetCounts& into, const DatasetCounts& c) {
  into.drives += c.drives;
  into.frames += c.frames;
  into.objects += c.objects;
  into.important += c.important;
  into.degenerate += c.degenerate;
  into.tracks += c.tracks;
}

std::string json_string(const std::string& s) {
  std::string out = "\"";
  for (char c : s) {
    if (c == '"' || c == '\\') out += '\\';
    if (static_cast<unsigned char>(c) < 0x20) {
      char buf[8];
      std::snprintf(buf, sizeof buf, "\\u%04x", c);
      out += buf;
      continue;
    }
    out += c;
  }
  return out + "\"";
}

std::string counts_json(const DatasetCounts& c) {
  std::ostringstream o;
  o << "\"drives\": " << c.drives << ", \"frames\": " << c.frames << ", \"objects\": " << c.objects
    << ", \"important\": " << c.important << ", \"degenerate\": " << c.degenerate
    << ", \"tracks\": " << c.tracks;
  return o.str();
}

}  // namespace

DatasetStats compute_stats(const std::vector<Drive>& drives) {
  DatasetStats stats;
  for (const auto& d : drives) {
    DatasetCounts c;
    c.drives = 1;
    std::set<int> frames, tracks;
    for (const auto& r : d.rows) {
      frames.insert(r.frame);
      tracks.insert(r.obj_id);
      ++c.objects;
      c.important += r.label == 1;
      c.degenerate += r.box.degenerate();
    }
    c.frames = static_cast<long>(frames.size());
    c.tracks = static_cast<long>(tracks.size());
    stats.per_drive[d.id] = c;
    add(stats.total, c);
    if (!d.raw_dir.empty()) {
      RawCounts raw;
      raw.num_frames = d.num_frames;
      raw.image_width = d.image_width;
      raw.image_height = d.image_height;
      raw.oxts_records = static_cast<long>(d.yaw_rate_deg_s.size());
      for (double e : d.yaw_rate_deg_s) raw.max_abs_yaw_rate_deg_s = std::max(raw.max_abs_yaw_rate_deg_s, std::fabs(e));
      stats.raw[d.id] = raw;
    }
  }
  return stats;
}

std::string stats_to_json(const DatasetStats& stats) {
  std::ostringstream o;
  o << "{" << counts_json(stats.total) << ",\n \"per_drive\": {";
  bool first = true;
  for (const auto& [id, c] : stats.per_drive) {
    o << (first ? "\n" : ",\n") << "  " << json_string(id) << ": {" << counts_json(c);
    first = false;
    auto raw = stats.raw.find(id);
    if (raw != stats.raw.end()) {
      char yaw[32];
      std::snprintf(yaw, sizeof yaw, "%.6g", raw->second.max_abs_yaw_rate_deg_s);
      o << ", \"raw_frames\": " << raw->second.num_frames << ", \"image_width\": "
        << raw->second.image_width << ", \"image_height\": " << raw->second.image_height
        << ", \"oxts_records\": " << raw->second.oxts_records
        << ", \"max_abs_yaw_rate_deg_s\": " << yaw;
    }
    o << "}";
  }
  o << (first ? "}" : "\n }") << "}\n";
  return o.str();
}

std::string stats_table(const DatasetStats& stats) {
  const bool with_raw = !stats.raw.empty();
  std::ostringstream o;
  char line[256];
  std::snprintf(line, sizeof line, "%-8s %8s %8s %9s %10s %7s", "drive", "frames", "objects",
                "important", "degenerate", "tracks");
  o << line;
  if (with_raw) {
    std::snprintf(line, sizeof line, " %10s %9s %5s %12s", "raw frames", "size", "oxts", "max|E| deg/s");
    o << line;
  }
  o << "\n";
  auto row = [&](const std::string& name, const DatasetCounts& c) {
    std::snprintf(line, sizeof line, "%-8s %8ld %8ld %9ld %10ld %7ld", name.c_str(), c.frames,
                  c.objects, c.important, c.degenerate, c.tracks);
    o << line;
  };
  for (const auto& [id, c] : stats.per_drive) {
    row(id, c);
    auto raw = stats.raw.find(id);
    if (raw != stats.raw.end()) {
      const RawCounts& r = raw->second;
      std::string size = std::to_string(r.image_width) + "x" + std::to_string(r.image_height);
      std::snprintf(line, sizeof line, " %10ld %9s %5ld %12.2f", r.num_frames, size.c_str(),
                    r.oxts_records, r.max_abs_yaw_rate_deg_s);
      o << line;
    } else if (with_raw) {
      std::snprintf(line, sizeof line, " %10s %9s %5s %12s", "-", "-", "-", "-");
      o << line;
    }
    o << "\n";
  }
  row("total", stats.total);
  o << "\n";
  const double share = stats.total.objects ? 100.0 * stats.total.important / stats.total.objects : 0.0;
  std::snprintf(line, sizeof line,
                "%ld drives (scenes), %ld annotated frames, %ld objects (%.1f %% important), "
                "%ld degenerate boxes, %ld tracks\n",
                stats.total.drives, stats.total.frames, stats.total.objects, share,
                stats.total.degenerate, stats.total.tracks);
  o << line;
  return o.str();
}

}  // namespace toi::data
