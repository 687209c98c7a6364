#include "data/parsers.h"

#include <algorithm>
#include <climits>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <limits>
#include <regex>
#include <set>

#include "core/error.h"
#include "core/text.h"

namespace toi::data {
namespace fs = std::filesystem;

namespace {

// The fields of one line, refusing any other column count.
std::vector<std::string_view> fields_exactly(const TextLine& line, size_t count,
                                             const std::string& origin, const char* layout) {
  auto fields = split_fields(line.text);
  if (fields.size() != count) {
    throw Error(origin, line.number,
                "expected " + std::to_string(count) + " columns (" + layout + "), got " +
                    std::to_string(fields.size()));
  }
  return fields;
}

int parse_non_negative(std::string_view field, const std::string& origin, long line,
                       const char* what) {
  long v = parse_int(field, origin, line, what);
  if (v < 0 || v > 1000000000L) {
    throw Error(origin, line,
                std::string("expected a non-negative ") + what + ", got '" + std::string(field) + "'");
  }
  return static_cast<int>(v);
}

int parse_in_range(std::string_view field, const std::string& origin, long line, const char* what,
                   int lo, int hi) {
  long v = parse_int(field, origin, line, what);
  if (v < lo || v > hi) {
    throw Error(origin, line,
                std::string("expected ") + what + " in " + std::to_string(lo) + ".." +
                    std::to_string(hi) + ", got '" + std::string(field) + "'");
  }
  return static_cast<int>(v);
}

float parse_float(std::string_view field, const std::string& origin, long line, const char* what) {
  double v = parse_double(field, origin, line, what);
  if (std::fabs(v) > std::numeric_limits<float>::max()) {  // would become +-inf as a float
    throw Error(origin, line,
                std::string("expected a number within float range for ") + what + ", got '" +
                    std::string(field) + "'");
  }
  return static_cast<float>(v);
}

// Subject folders S1..S18 (any S<number>) directly under `root`, in numeric order.
std::vector<std::pair<int, fs::path>> subject_dirs(const std::string& root) {
  std::error_code ec;
  if (!fs::is_directory(root, ec)) throw Error(root, 0, "expected an Ohn-Bar folder holding S1..S18");
  static const std::regex kSubject("S([0-9]+)");
  std::vector<std::pair<int, fs::path>> dirs;
  for (const auto& entry : fs::directory_iterator(root)) {
    std::smatch m;
    std::string name = entry.path().filename().string();
    if (entry.is_directory() && std::regex_match(name, m, kSubject))
      dirs.emplace_back(std::stoi(m[1].str()), entry.path());
  }
  if (dirs.empty()) throw Error(root, 0, "expected subject folders S1..S18, found none");
  std::sort(dirs.begin(), dirs.end());
  return dirs;
}

// `YYYY_MM_DD_drive_XXXX_sync<digits>.txt` -> "XXXX"; empty when the name does not match.
std::string ohnbar_drive_of(const std::string& file_name) {
  static const std::regex kName("[0-9]{4}_[0-9]{2}_[0-9]{2}_drive_([0-9]{4})_sync[0-9]*\\.txt");
  std::smatch m;
  return std::regex_match(file_name, m, kName) ? m[1].str() : std::string();
}

// Days since 1970-01-01 of a proleptic Gregorian date (H. Hinnant's days_from_civil).
long days_from_civil(long y, long m, long d) {
  y -= m <= 2;
  const long era = (y >= 0 ? y : y - 399) / 400;
  const long yoe = y - era * 400;
  const long doy = (153 * (m + (m > 2 ? -3 : 9)) + 2) / 5 + d - 1;
  const long doe = yoe * 365 + yoe / 4 - yoe / 100 + doy;
  return era * 146097 + doe - 719468;
}

}  // namespace

std::vector<AnnotationRow> parse_toi(std::string_view text, const std::string& origin) {
  std::vector<AnnotationRow> rows;
  std::map<std::pair<int, int>, long> seen;  // (frame, obj_id) -> line
  for (const auto& line : split_lines(text)) {
    auto f = fields_exactly(line, 7, origin, "frame obj_id x1 y1 x2 y2 label");
    AnnotationRow r;
    r.frame = parse_non_negative(f[0], origin, line.number, "frame");
    r.obj_id = parse_non_negative(f[1], origin, line.number, "obj_id");
    r.box.x1 = parse_float(f[2], origin, line.number, "x1");
    r.box.y1 = parse_float(f[3], origin, line.number, "y1");
    r.box.x2 = parse_float(f[4], origin, line.number, "x2");
    r.box.y2 = parse_float(f[5], origin, line.number, "y2");
    r.label = parse_in_range(f[6], origin, line.number, "label", 0, 1);
    auto [it, fresh] = seen.emplace(std::make_pair(r.frame, r.obj_id), line.number);
    if (!fresh) {
      throw Error(origin, line.number,
                  "expected one box per (frame, obj_id), but frame " + std::to_string(r.frame) +
                      " obj_id " + std::to_string(r.obj_id) + " repeats line " +
                      std::to_string(it->second));
    }
    rows.push_back(r);
  }
  return rows;
}

std::vector<OhnBarRow> parse_ohnbar(std::string_view text, const std::string& origin) {
  std::vector<OhnBarRow> rows;
  for (const auto& line : split_lines(text)) {
    auto f = fields_exactly(line, 7, origin, "frame obj_id x y w h rank");
    OhnBarRow r;
    r.frame = parse_non_negative(f[0], origin, line.number, "frame");
    r.obj_id = parse_non_negative(f[1], origin, line.number, "obj_id");
    r.x = parse_float(f[2], origin, line.number, "x");
    r.y = parse_float(f[3], origin, line.number, "y");
    r.w = parse_float(f[4], origin, line.number, "w");
    r.h = parse_float(f[5], origin, line.number, "h");
    r.rank = parse_in_range(f[6], origin, line.number, "rank", 1, 3);
    rows.push_back(r);
  }
  return rows;
}

OxtsRecord parse_oxts(std::string_view text, const std::string& origin) {
  auto lines = split_lines(text);
  if (lines.size() != 1) {
    throw Error(origin, lines.empty() ? 0 : lines[1].number,
                "expected exactly one line of 30 OXTS values, got " + std::to_string(lines.size()) +
                    " lines");
  }
  auto f = fields_exactly(lines[0], 30, origin, "lat lon alt roll pitch yaw ... orimode");
  OxtsRecord rec;
  for (size_t i = 0; i < f.size(); ++i) {
    std::string what = "OXTS value " + std::to_string(i);
    rec.values[i] = parse_double(f[i], origin, lines[0].number, what.c_str());
  }
  return rec;
}

std::vector<double> parse_timestamps(std::string_view text, const std::string& origin) {
  static const std::regex kStamp(
      "([0-9]{4})-([0-9]{2})-([0-9]{2}) ([0-9]{2}):([0-9]{2}):([0-9]{2}(\\.[0-9]+)?)");
  std::vector<double> seconds;
  long first_day = 0;
  for (const auto& line : split_lines(text)) {
    auto f = split_fields(line.text);
    std::string joined = f.size() == 2 ? std::string(f[0]) + " " + std::string(f[1]) : "";
    std::smatch m;
    if (!std::regex_match(joined, m, kStamp)) {
      throw Error(origin, line.number,
                  "expected a timestamp 'YYYY-MM-DD HH:MM:SS.fffffffff', got '" +
                      std::string(line.text) + "'");
    }
    long month = std::stol(m[2].str()), day_of_month = std::stol(m[3].str());
    long hour = std::stol(m[4].str()), minute = std::stol(m[5].str());
    double second = std::stod(m[6].str());
    if (month < 1 || month > 12 || day_of_month < 1 || day_of_month > 31 || hour > 23 ||
        minute > 59 || second >= 61.0) {
      throw Error(origin, line.number, "expected a valid date and time, got '" + joined + "'");
    }
    long day = days_from_civil(std::stol(m[1].str()), month, day_of_month);
    if (seconds.empty()) first_day = day;
    // Seconds since midnight of the first day; made relative to the first stamp below.
    seconds.push_back(static_cast<double>(day - first_day) * 86400.0 + hour * 3600.0 +
                      minute * 60.0 + second);
  }
  if (seconds.empty()) throw Error(origin, 0, "expected at least one timestamp, the file is empty");
  const double t0 = seconds.front();
  for (double& s : seconds) s -= t0;
  return seconds;
}

std::vector<TrackingRow> parse_kitti_tracking(std::string_view text, const std::string& origin) {
  static const std::set<std::string> kTypes = {"Car",     "Van",  "Truck", "Pedestrian",
                                               "Person_sitting", "Cyclist", "Tram",
                                               "Misc",    "DontCare"};
  std::vector<TrackingRow> rows;
  for (const auto& line : split_lines(text)) {
    auto f = fields_exactly(line, 17, origin,
                            "frame track_id type truncated occluded alpha x1 y1 x2 y2 h w l x y z ry");
    const long n = line.number;
    TrackingRow r;
    r.frame = parse_non_negative(f[0], origin, n, "frame");
    r.type = std::string(f[2]);
    if (!kTypes.count(r.type)) {
      throw Error(origin, n,
                  "expected an object type (Car, Van, Truck, Pedestrian, Person_sitting, Cyclist, "
                  "Tram, Misc, DontCare), got '" + r.type + "'");
    }
    // Every number must parse, DontCare rows included; only then are DontCare rows dropped.
    r.track_id = parse_in_range(f[1], origin, n, "track_id", INT_MIN, INT_MAX);
    r.truncated = parse_in_range(f[3], origin, n, "truncated", INT_MIN, INT_MAX);
    r.occluded = parse_in_range(f[4], origin, n, "occluded", INT_MIN, INT_MAX);
    r.alpha = parse_double(f[5], origin, n, "alpha");
    r.box.x1 = parse_float(f[6], origin, n, "left");
    r.box.y1 = parse_float(f[7], origin, n, "top");
    r.box.x2 = parse_float(f[8], origin, n, "right");
    r.box.y2 = parse_float(f[9], origin, n, "bottom");
    r.dimensions = {parse_double(f[10], origin, n, "height"), parse_double(f[11], origin, n, "width"),
                    parse_double(f[12], origin, n, "length")};
    r.location = {parse_double(f[13], origin, n, "x"), parse_double(f[14], origin, n, "y"),
                  parse_double(f[15], origin, n, "z")};
    r.rotation_y = parse_double(f[16], origin, n, "rotation_y");
    if (r.type == "DontCare") continue;
    if (r.track_id < 0) throw Error(origin, n, "expected a non-negative track_id for a " + r.type);
    if (r.truncated < 0 || r.truncated > 2)
      throw Error(origin, n, "expected truncated in 0..2, got " + std::string(f[3]));
    if (r.occluded < 0 || r.occluded > 3)
      throw Error(origin, n, "expected occluded in 0..3, got " + std::string(f[4]));
    rows.push_back(r);
  }
  return rows;
}

std::vector<Lane> parse_culane_lines(std::string_view text, const std::string& origin) {
  std::vector<Lane> lanes;
  for (const auto& line : split_lines(text)) {
    auto f = split_fields(line.text);
    if (f.size() % 2 != 0) {
      throw Error(origin, line.number,
                  "expected pairs 'x y x y ...', got an odd number of values (" +
                      std::to_string(f.size()) + ")");
    }
    if (f.size() < 4) {
      throw Error(origin, line.number,
                  "expected a lane of at least 2 points, got " + std::to_string(f.size() / 2));
    }
    Lane lane;
    for (size_t i = 0; i < f.size(); i += 2) {
      lane.points.emplace_back(parse_float(f[i], origin, line.number, "x"),
                               parse_float(f[i + 1], origin, line.number, "y"));
    }
    lanes.push_back(std::move(lane));
  }
  return lanes;
}

// ---- folder readers ----------------------------------------------------------------------

std::vector<OxtsRecord> read_oxts_folder(const std::string& drive_dir) {
  const fs::path dir = fs::path(drive_dir) / "oxts" / "data";
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) throw Error(dir.string(), 0, "expected an OXTS folder oxts/data");
  static const std::regex kName("([0-9]{10})\\.txt");
  std::vector<int> frames;
  for (const auto& entry : fs::directory_iterator(dir)) {
    std::smatch m;
    std::string name = entry.path().filename().string();
    if (std::regex_match(name, m, kName)) frames.push_back(std::stoi(m[1].str()));
  }
  std::sort(frames.begin(), frames.end());
  if (frames.empty()) throw Error(dir.string(), 0, "expected OXTS files %010d.txt, found none");
  std::vector<OxtsRecord> records;
  records.reserve(frames.size());
  for (size_t i = 0; i < frames.size(); ++i) {
    char name[32];
    std::snprintf(name, sizeof name, "%010zu.txt", i);
    const std::string path = (dir / name).string();
    if (frames[i] != static_cast<int>(i)) {
      throw Error(path, 0, "expected OXTS files numbered 0.." + std::to_string(frames.size() - 1) +
                               " without gaps; this one is missing");
    }
    records.push_back(parse_oxts(read_file(path), path));
  }
  return records;
}

int median_rank(std::vector<int> ranks) {
  if (ranks.empty()) throw Error("median_rank: expected at least one rank");
  std::sort(ranks.begin(), ranks.end());
  return ranks[(ranks.size() - 1) / 2];
}

std::vector<AnnotationRow> read_ohnbar_drive(
    const std::string& root, const std::string& drive_id, int important_rank,
    std::map<std::pair<int, int>, std::vector<int>>* votes) {
  struct Vote {
    std::vector<int> ranks;  // one per subject, in subject order
    Box box;                 // from the first subject that ranked the object
  };
  std::map<std::pair<int, int>, Vote> objects;
  int subjects = 0;
  for (const auto& [number, dir] : subject_dirs(root)) {
    std::string file;
    for (const auto& entry : fs::directory_iterator(dir)) {  // not recursive: old/, new/ ignored
      if (!entry.is_regular_file()) continue;
      if (ohnbar_drive_of(entry.path().filename().string()) != drive_id) continue;
      if (!file.empty()) {
        throw Error(entry.path().string(), 0,
                    "expected one file per subject and drive, but " + file + " is for drive " +
                        drive_id + " too");
      }
      file = entry.path().string();
    }
    if (file.empty()) continue;  // this subject did not rank the drive
    ++subjects;
    // A subject that ranked an object more than once: the last line is their final answer.
    std::map<std::pair<int, int>, OhnBarRow> answers;
    for (const auto& r : parse_ohnbar(read_file(file), file)) answers[{r.frame, r.obj_id}] = r;
    for (const auto& [key, r] : answers) {
      auto [it, fresh] = objects.try_emplace(key);
      if (fresh) it->second.box = Box{r.x, r.y, r.x + r.w, r.y + r.h};
      it->second.ranks.push_back(r.rank);
    }
  }
  if (subjects == 0) {
    throw Error(root, 0,
                "expected files 2011_09_26_drive_" + drive_id + "_sync*.txt in a subject folder, found none");
  }
  std::vector<AnnotationRow> rows;
  rows.reserve(objects.size());
  for (const auto& [key, vote] : objects) {
    AnnotationRow r;
    r.frame = key.first;
    r.obj_id = key.second;
    r.box = vote.box;
    r.label = median_rank(vote.ranks) <= important_rank ? 1 : 0;
    rows.push_back(r);
    if (votes) (*votes)[key] = vote.ranks;
  }
  return rows;  // sorted by (frame, obj_id): the map's order
}

std::vector<std::string> list_ohnbar_drives(const std::string& root) {
  std::set<std::string> ids;
  for (const auto& [number, dir] : subject_dirs(root)) {
    for (const auto& entry : fs::directory_iterator(dir)) {
      if (!entry.is_regular_file()) continue;
      std::string id = ohnbar_drive_of(entry.path().filename().string());
      if (!id.empty()) ids.insert(id);
    }
  }
  return {ids.begin(), ids.end()};
}

}  // namespace toi::data
