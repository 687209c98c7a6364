#include "data/parsers.h"

#include <algorithm>
#include <cctype>
#include <climits>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iterator>
#include <limits>
#include <regex>
#include <set>

#include "core/error.h"
#include "core/text.h"
#include "data/pchip.h"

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

// The fields of a line of comma-separated values (spaces around commas trimmed), or of
// whitespace-separated values when the line has no comma. An empty field is an error.
std::vector<std::string_view> csv_fields(const TextLine& line, const std::string& origin) {
  if (line.text.find(',') == std::string_view::npos) return split_fields(line.text);
  std::vector<std::string_view> out;
  std::string_view rest = line.text;
  while (true) {
    const size_t comma = rest.find(',');
    std::string_view field = rest.substr(0, comma);
    while (!field.empty() && std::isspace(static_cast<unsigned char>(field.front()))) field.remove_prefix(1);
    while (!field.empty() && std::isspace(static_cast<unsigned char>(field.back()))) field.remove_suffix(1);
    if (field.empty())
      throw Error(origin, line.number, "empty column " + std::to_string(out.size() + 1) + " (expected a number)");
    out.push_back(field);
    if (comma == std::string_view::npos) break;
    rest.remove_prefix(comma + 1);
  }
  return out;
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

namespace {
constexpr const char* kKittiTypeList =
    "an object type (Car, Van, Truck, Pedestrian, Person_sitting, Cyclist, Tram, Misc, DontCare)";
const std::set<std::string>& kitti_types() {
  static const std::set<std::string> kTypes = {"Car", "Van", "Truck", "Pedestrian", "Person_sitting",
                                               "Cyclist", "Tram", "Misc", "DontCare"};
  return kTypes;
}
}  // namespace

std::vector<TrackingRow> parse_kitti_tracking(std::string_view text, const std::string& origin) {
  const auto& kTypes = kitti_types();
  std::vector<TrackingRow> rows;
  for (const auto& line : split_lines(text)) {
    auto f = fields_exactly(line, 17, origin,
                            "frame track_id type truncated occluded alpha x1 y1 x2 y2 h w l x y z ry");
    const long n = line.number;
    TrackingRow r;
    r.frame = parse_non_negative(f[0], origin, n, "frame");
    r.type = std::string(f[2]);
    if (!kTypes.count(r.type)) {
      throw Error(origin, n, std::string("expected ") + kKittiTypeList + ", got '" + r.type + "'");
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

std::vector<MotRow> parse_mot(std::string_view text, const std::string& origin) {
  std::vector<MotRow> rows;
  for (const auto& line : split_lines(text)) {
    const auto f = csv_fields(line, origin);
    const long n = line.number;
    if (f.size() < 6 || f.size() > 10)
      throw Error(origin, n,
                  "expected 6 to 10 columns (frame, id, bb_left, bb_top, bb_width, bb_height, conf, ...), got " +
                      std::to_string(f.size()));
    MotRow r;
    r.frame = parse_in_range(f[0], origin, n, "frame (MOT frames start at 1)", 1, 1000000000) - 1;
    r.track_id = parse_in_range(f[1], origin, n, "id", -1, INT_MAX);
    if (r.track_id < 0)
      throw Error(origin, n, "id -1 is an untracked detection: toi needs track ids (run a tracker first)");
    const float left = parse_float(f[2], origin, n, "bb_left"), top = parse_float(f[3], origin, n, "bb_top");
    const float width = parse_float(f[4], origin, n, "bb_width"), height = parse_float(f[5], origin, n, "bb_height");
    if (width < 0 || height < 0)
      throw Error(origin, n, "expected bb_width and bb_height >= 0, got " + std::string(f[4]) + ", " + std::string(f[5]));
    r.box = Box{left, top, left + width, top + height};
    if (!std::isfinite(r.box.x2) || !std::isfinite(r.box.y2))
      throw Error(origin, n, "bb_left + bb_width or bb_top + bb_height is beyond float range");
    if (f.size() > 6) r.conf = parse_double(f[6], origin, n, "conf");
    for (size_t i = 7; i < f.size(); ++i) parse_double(f[i], origin, n, "column 8-10");
    if (r.conf != 0) rows.push_back(r);
  }
  return rows;
}

namespace {

// A detection's box and score, checked: finite, positive size, score in [0, 1].
void check_detection(const Detection& d, const std::string& origin, long n) {
  if (!(d.box.x2 > d.box.x1) || !(d.box.y2 > d.box.y1))
    throw Error(origin, n, "expected a detection box of positive width and height");
  if (!std::isfinite(d.box.x2) || !std::isfinite(d.box.y2))
    throw Error(origin, n, "box right or bottom edge is beyond float range");
  if (!(d.score >= 0 && d.score <= 1))
    throw Error(origin, n, "expected a detection score in [0, 1], got " + std::to_string(d.score));
}

// Frames must not go back: an online tracker consumes them in time order. `first` is the
// file's number of frame 0 (1 for MOT), so the message quotes the file's own numbers.
void check_frame_order(int frame, int& last, int first, const std::string& origin, long n) {
  if (frame < last)
    throw Error(origin, n,
                "detections out of order: frame " + std::to_string(frame + first) + " after frame " +
                    std::to_string(last + first) + " (expected non-decreasing frames)");
  last = frame;
}

}  // namespace

std::vector<Detection> parse_mot_detections(std::string_view text, const std::string& origin) {
  std::vector<Detection> rows;
  int last = -1;
  for (const auto& line : split_lines(text)) {
    const auto f = csv_fields(line, origin);
    const long n = line.number;
    if (f.size() < 7 || f.size() > 10)
      throw Error(origin, n,
                  "expected 7 to 10 columns (frame, -1, bb_left, bb_top, bb_width, bb_height, score, ...), got " +
                      std::to_string(f.size()));
    Detection d;
    d.frame = parse_in_range(f[0], origin, n, "frame (MOT frames start at 1)", 1, 1000000000) - 1;
    parse_double(f[1], origin, n, "id");
    const float left = parse_float(f[2], origin, n, "bb_left"), top = parse_float(f[3], origin, n, "bb_top");
    const float width = parse_float(f[4], origin, n, "bb_width"), height = parse_float(f[5], origin, n, "bb_height");
    if (!(width > 0) || !(height > 0))
      throw Error(origin, n, "expected bb_width and bb_height > 0, got " + std::string(f[4]) + ", " + std::string(f[5]));
    d.box = Box{left, top, left + width, top + height};
    d.score = parse_double(f[6], origin, n, "score");
    for (size_t i = 7; i < f.size(); ++i) parse_double(f[i], origin, n, "column 8-10");
    check_detection(d, origin, n);
    check_frame_order(d.frame, last, 1, origin, n);
    rows.push_back(d);
  }
  return rows;
}

std::vector<Detection> parse_kitti_detections(std::string_view text, const std::string& origin) {
  std::vector<Detection> rows;
  int last = -1;
  for (const auto& line : split_lines(text)) {
    auto f = fields_exactly(line, 18, origin,
                            "frame track_id type truncated occluded alpha x1 y1 x2 y2 h w l x y z ry score");
    const long n = line.number;
    Detection d;
    d.frame = parse_non_negative(f[0], origin, n, "frame");
    parse_double(f[1], origin, n, "track_id");
    d.type = std::string(f[2]);
    if (!kitti_types().count(d.type))
      throw Error(origin, n, std::string("expected ") + kKittiTypeList + ", got '" + d.type + "'");
    for (size_t i = 3; i < 17; ++i) parse_double(f[i], origin, n, "columns 4-17");
    d.box = Box{parse_float(f[6], origin, n, "left"), parse_float(f[7], origin, n, "top"),
                parse_float(f[8], origin, n, "right"), parse_float(f[9], origin, n, "bottom")};
    d.score = parse_double(f[17], origin, n, "score");
    if (d.type == "DontCare") continue;
    check_detection(d, origin, n);
    check_frame_order(d.frame, last, 0, origin, n);
    rows.push_back(d);
  }
  return rows;
}

std::vector<Detection> parse_detections(std::string_view text, const std::string& origin,
                                        const std::string& format) {
  if (format == "mot") return parse_mot_detections(text, origin);
  if (format == "kitti") return parse_kitti_detections(text, origin);
  throw Error(origin, 0, "unknown detections format '" + format + "' (expected mot or kitti)");
}

std::string mot_detection_rows(const std::vector<Detection>& detections) {
  std::string out;
  char buf[160];
  for (const auto& d : detections) {
    std::snprintf(buf, sizeof buf, "%d,-1,%.2f,%.2f,%.2f,%.2f,%.6f,-1,-1,-1\n", d.frame + 1, d.box.x1,
                  d.box.y1, d.box.width(), d.box.height(), d.score);
    out += buf;
  }
  return out;
}

CameraIntrinsics parse_kitti_calibration(std::string_view text, const std::string& origin,
                                         const std::string& camera) {
  const std::string key = "P_rect_" + camera + ":";
  for (const auto& line : split_lines(text)) {
    auto f = split_fields(line.text);
    if (f.empty() || f[0] != key) continue;
    if (f.size() != 13)
      throw Error(origin, line.number,
                  "expected " + key + " followed by 12 numbers (a 3x4 projection matrix), got " +
                      std::to_string(f.size() - 1));
    std::array<double, 12> p{};
    for (size_t i = 0; i < 12; ++i) p[i] = parse_double(f[i + 1], origin, line.number, key.c_str());
    if (!(p[0] > 0) || !(p[5] > 0))
      throw Error(origin, line.number, "expected positive focal lengths in " + key + ", got " +
                                           std::string(f[1]) + " and " + std::string(f[6]));
    return CameraIntrinsics{p[0], p[5], p[2], p[6]};
  }
  throw Error(origin, 0, "no " + key + " line (expected KITTI's calib_cam_to_cam.txt)");
}

std::vector<double> parse_yaw_csv(std::string_view text, const std::string& origin) {
  std::vector<double> yaw;
  for (const auto& line : split_lines(text)) {
    const auto f = csv_fields(line, origin);
    if (yaw.empty() && !f.empty() && f[0] == "frame") continue;  // header
    if (f.size() != 2)
      throw Error(origin, line.number, "expected 2 columns (frame, yaw_rate_deg_s), got " + std::to_string(f.size()));
    const long frame = parse_int(f[0], origin, line.number, "frame");
    if (frame != static_cast<long>(yaw.size()))
      throw Error(origin, line.number,
                  "expected frame " + std::to_string(yaw.size()) + " (frames 0, 1, 2, ... in order), got " +
                      std::string(f[0]));
    yaw.push_back(parse_double(f[1], origin, line.number, "yaw_rate_deg_s"));
  }
  if (yaw.empty()) throw Error(origin, 0, "no yaw rates (expected lines `frame,yaw_rate_deg_s`)");
  return yaw;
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
  return read_oxts_records(dir.string());
}

std::vector<OxtsRecord> read_oxts_records(const std::string& data_dir) {
  const fs::path dir = data_dir;
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) throw Error(dir.string(), 0, "expected a folder of OXTS files %010d.txt");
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

OhnBarMerge ohnbar_merge_from_name(const std::string& name) {
  if (name == "annotated") return OhnBarMerge::kAnnotated;
  if (name == "pchip") return OhnBarMerge::kPchip;
  throw Error("data.ohnbar_merge: expected pchip or annotated, got '" + name + "'");
}

int median_rank(std::vector<int> ranks) {
  if (ranks.empty()) throw Error("median_rank: expected at least one rank");
  std::sort(ranks.begin(), ranks.end());
  return ranks[(ranks.size() - 1) / 2];
}

int median_rank_up(std::vector<int> ranks) {
  if (ranks.empty()) throw Error("median_rank_up: expected at least one rank");
  std::sort(ranks.begin(), ranks.end());
  const size_t n = ranks.size();
  if (n % 2 == 1) return ranks[n / 2];
  const int sum = ranks[n / 2 - 1] + ranks[n / 2];
  return sum / 2 + sum % 2;  // ceil(sum / 2) for the positive ranks 1..3
}

std::vector<int> interpolate_track_ranks(const std::vector<int>& frames,
                                         const std::vector<int>& ranks, int first, int last) {
  if (frames.empty() || frames.size() != ranks.size()) {
    throw Error(
        "interpolate_track_ranks: expected one rank per frame and at least one frame, got " +
        std::to_string(frames.size()) + " frames and " + std::to_string(ranks.size()) + " ranks");
  }
  if (last < first) {
    throw Error("interpolate_track_ranks: expected first <= last, got " + std::to_string(first) +
                " > " + std::to_string(last));
  }
  const size_t count = static_cast<size_t>(last - first) + 1;
  if (frames.size() == 1) return std::vector<int>(count, ranks[0]);  // constant, as Ohn-Bar's
  std::vector<double> x(frames.begin(), frames.end()), y(ranks.begin(), ranks.end()), xq(count);
  for (size_t i = 0; i < count; ++i) xq[i] = first + static_cast<double>(i);
  std::vector<int> out(count);
  const std::vector<double> values = pchip(x, y, xq);
  for (size_t i = 0; i < count; ++i) {
    // MATLAB's round takes a half away from zero. Where the interpolant is exactly a half, the
    // double can land 1 ulp below it (pchip({0,10,20}, {3,1,3}, 5) = 1.4999999999999998 by
    // ppval's Horner order): a value within 1e-9 of a half counts as the half.
    const double v = values[i];
    const double rounded = std::fabs(v - std::trunc(v)) >= 0.5 - 1e-9
                               ? std::trunc(v) + (v < 0 ? -1.0 : 1.0)
                               : std::trunc(v);
    out[i] = std::clamp(static_cast<int>(rounded), 1, 3);
  }
  return out;
}

namespace {

using FrameObj = std::pair<int, int>;

// Per subject that has a file for the drive (in subject order), its final answer per
// (frame, obj_id): a subject that ranked an object more than once counts with its last line.
std::vector<std::map<FrameObj, OhnBarRow>> read_ohnbar_subjects(const std::string& root,
                                                                const std::string& drive_id) {
  std::vector<std::map<FrameObj, OhnBarRow>> subjects;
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
    std::map<FrameObj, OhnBarRow> answers;
    for (const auto& r : parse_ohnbar(read_file(file), file)) answers[{r.frame, r.obj_id}] = r;
    subjects.push_back(std::move(answers));
  }
  if (subjects.empty()) {
    throw Error(root, 0,
                "expected files 2011_09_26_drive_" + drive_id +
                    "_sync*.txt in a subject folder, found none");
  }
  return subjects;
}

Box box_of(const OhnBarRow& r) { return Box{r.x, r.y, r.x + r.w, r.y + r.h}; }

// Every-10th annotated frames only, lower median.
std::vector<AnnotationRow> merge_annotated(
    const std::vector<std::map<FrameObj, OhnBarRow>>& subjects, int important_rank,
    std::map<FrameObj, std::vector<int>>* votes) {
  struct Vote {
    std::vector<int> ranks;  // one per subject, in subject order
    Box box;                 // from the first subject that ranked the object
  };
  std::map<FrameObj, Vote> objects;
  for (const auto& answers : subjects) {
    for (const auto& [key, r] : answers) {
      auto [it, fresh] = objects.try_emplace(key);
      if (fresh) it->second.box = box_of(r);
      it->second.ranks.push_back(r.rank);
    }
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

// The box of a track at `frame` from its annotated boxes (frame -> first subject's row):
// exact at an annotated frame, (x, y, w, h) linear between the nearest two, held outside.
Box track_box_at(const std::map<int, OhnBarRow>& boxes, int frame) {
  auto next = boxes.lower_bound(frame);
  if (next != boxes.end() && next->first == frame) return box_of(next->second);
  if (next == boxes.begin()) return box_of(next->second);
  auto prev = std::prev(next);
  if (next == boxes.end()) return box_of(prev->second);
  const double t = double(frame - prev->first) / double(next->first - prev->first);
  auto lerp = [t](float a, float b) { return static_cast<float>(a + t * (double(b) - a)); };
  const OhnBarRow &a = prev->second, &b = next->second;
  OhnBarRow r;
  r.x = lerp(a.x, b.x);
  r.y = lerp(a.y, b.y);
  r.w = lerp(a.w, b.w);
  r.h = lerp(a.h, b.h);
  return box_of(r);
}

// Ohn-Bar's code: per subject pchip along each track, median rounded up, every frame.
std::vector<AnnotationRow> merge_pchip(const std::vector<std::map<FrameObj, OhnBarRow>>& subjects,
                                       int important_rank,
                                       std::map<FrameObj, std::vector<int>>* votes) {
  struct SubjectTrack {
    std::vector<int> frames, ranks;  // this subject's annotations of the track, by frame
  };
  struct Track {
    std::map<size_t, SubjectTrack> by_subject;  // subject index -> its annotations
    std::map<int, OhnBarRow> boxes;             // annotated frame -> first subject's row
  };
  std::map<int, Track> tracks;  // obj_id -> track
  for (size_t s = 0; s < subjects.size(); ++s) {
    for (const auto& [key, r] : subjects[s]) {  // by (frame, obj_id): frames increase per track
      Track& track = tracks[key.second];
      SubjectTrack& mine = track.by_subject[s];
      mine.frames.push_back(key.first);
      mine.ranks.push_back(r.rank);
      track.boxes.try_emplace(key.first, r);  // subjects come in order: the first one stays
    }
  }
  std::vector<AnnotationRow> rows;
  for (const auto& [obj_id, track] : tracks) {
    const int first = track.boxes.begin()->first, last = track.boxes.rbegin()->first;
    std::vector<std::vector<int>> spread;  // per voting subject, ranks at first..last
    for (const auto& [s, mine] : track.by_subject)
      spread.push_back(interpolate_track_ranks(mine.frames, mine.ranks, first, last));
    for (int f = first; f <= last; ++f) {
      std::vector<int> ranks;
      ranks.reserve(spread.size());
      for (const auto& v : spread) ranks.push_back(v[static_cast<size_t>(f - first)]);
      AnnotationRow r;
      r.frame = f;
      r.obj_id = obj_id;
      r.box = track_box_at(track.boxes, f);
      r.label = median_rank_up(ranks) <= important_rank ? 1 : 0;
      rows.push_back(r);
      if (votes) (*votes)[{f, obj_id}] = std::move(ranks);
    }
  }
  std::sort(rows.begin(), rows.end(), [](const AnnotationRow& a, const AnnotationRow& b) {
    return std::make_pair(a.frame, a.obj_id) < std::make_pair(b.frame, b.obj_id);
  });
  return rows;
}

}  // namespace

std::vector<AnnotationRow> read_ohnbar_drive(const std::string& root, const std::string& drive_id,
                                             int important_rank,
                                             std::map<std::pair<int, int>, std::vector<int>>* votes,
                                             OhnBarMerge merge) {
  const auto subjects = read_ohnbar_subjects(root, drive_id);
  return merge == OhnBarMerge::kPchip ? merge_pchip(subjects, important_rank, votes)
                                      : merge_annotated(subjects, important_rank, votes);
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
