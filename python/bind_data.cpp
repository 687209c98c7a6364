// toi.read_*: the data layer's readers of the real formats, as dicts of numpy columns.
#include <filesystem>

#include "bindings.h"
#include "core/error.h"
#include "core/text.h"
#include "data/parsers.h"
#include "numpy_convert.h"

namespace toi::python {

namespace {

namespace fs = std::filesystem;

// KITTI's dataformat.txt names of the 30 OXTS values, in order.
const char* const kOxtsNames[30] = {"lat", "lon", "alt", "roll", "pitch", "yaw", "vn", "ve", "vf", "vl",
                                    "vu", "ax", "ay", "az", "af", "al", "au", "wx", "wy", "wz",
                                    "wf", "wl", "wu", "pos_accuracy", "vel_accuracy", "navstat", "numsats",
                                    "posmode", "velmode", "orimode"};

// Rows with a frame, an id, a box and one more integer column, as numpy columns.
template <class Row, class Id, class Extra>
py::dict box_columns(const std::vector<Row>& rows, const char* id_name, Id id, const char* extra_name, Extra extra) {
  std::vector<int64_t> frame, ids, extras;
  std::vector<float> x1, y1, x2, y2;
  for (const auto& r : rows) {
    frame.push_back(r.frame);
    ids.push_back(id(r));
    x1.push_back(r.box.x1), y1.push_back(r.box.y1), x2.push_back(r.box.x2), y2.push_back(r.box.y2);
    extras.push_back(extra(r));
  }
  py::dict d;
  d["frame"] = column(frame);
  d[id_name] = column(ids);
  d["x1"] = column(x1), d["y1"] = column(y1), d["x2"] = column(x2), d["y2"] = column(y2);
  if (extra_name) d[extra_name] = column(extras);
  return d;
}

py::dict read_toi(const std::string& path) {
  auto rows = data::parse_toi(read_file(path), path);
  return box_columns(rows, "obj_id", [](const auto& r) { return r.obj_id; }, "label",
                     [](const auto& r) { return r.label; });
}

py::dict read_ohnbar_drive(const std::string& root, const std::string& drive, int important_rank,
                           const std::string& merge) {
  auto rows = data::read_ohnbar_drive(root, drive, important_rank, nullptr, data::ohnbar_merge_from_name(merge));
  py::dict d = box_columns(rows, "obj_id", [](const auto& r) { return r.obj_id; }, "label",
                           [](const auto& r) { return r.label; });
  d["drive"] = string_column(std::vector<std::string>(rows.size(), drive));
  return d;
}

// One drive, or every drive under root (concatenated, with a drive column).
py::dict read_ohnbar(const std::string& root, py::object drive, int important_rank, const std::string& merge) {
  if (!drive.is_none()) return read_ohnbar_drive(root, drive.cast<std::string>(), important_rank, merge);
  auto np = py::module_::import("numpy");
  py::dict out;
  std::vector<py::dict> parts;
  for (const auto& id : data::list_ohnbar_drives(root)) parts.push_back(read_ohnbar_drive(root, id, important_rank, merge));
  if (parts.empty()) throw Error(root, 0, "no Ohn-Bar drive files under the subject folders");
  for (const char* key : {"drive", "frame", "obj_id", "x1", "y1", "x2", "y2", "label"}) {
    py::list pieces;
    for (auto& p : parts) pieces.append(p[key]);
    out[key] = np.attr("concatenate")(pieces);
  }
  return out;
}

// A drive folder (DIR/oxts/data), an oxts folder (DIR/data) or the data folder itself.
py::dict read_oxts(const std::string& dir) {
  std::error_code ec;
  fs::path data_dir = dir;
  if (fs::is_directory(fs::path(dir) / "oxts" / "data", ec)) data_dir = fs::path(dir) / "oxts" / "data";
  else if (fs::is_directory(fs::path(dir) / "data", ec)) data_dir = fs::path(dir) / "data";
  const auto records = data::read_oxts_records(data_dir.string());
  py::dict d;
  for (int k = 0; k < 30; ++k) {
    std::vector<double> values;
    for (const auto& r : records) values.push_back(r.values[k]);
    d[kOxtsNames[k]] = column(values);
  }
  std::vector<double> yaw;
  for (const auto& r : records) yaw.push_back(r.yaw_rate_deg_s());
  d["yaw_rate_deg_s"] = column(yaw);
  return d;
}

py::dict read_kitti_tracking(const std::string& path) {
  auto rows = data::parse_kitti_tracking(read_file(path), path);
  py::dict d = box_columns(rows, "track_id", [](const auto& r) { return r.track_id; }, "truncated",
                           [](const auto& r) { return r.truncated; });
  std::vector<std::string> type;
  std::vector<int64_t> occluded;
  std::vector<double> alpha, h, w, l, x, y, z, ry;
  for (const auto& r : rows) {
    type.push_back(r.type);
    occluded.push_back(r.occluded);
    alpha.push_back(r.alpha), ry.push_back(r.rotation_y);
    h.push_back(r.dimensions[0]), w.push_back(r.dimensions[1]), l.push_back(r.dimensions[2]);
    x.push_back(r.location[0]), y.push_back(r.location[1]), z.push_back(r.location[2]);
  }
  d["type"] = string_column(type);
  d["occluded"] = column(occluded);
  d["alpha"] = column(alpha), d["rotation_y"] = column(ry);
  d["h"] = column(h), d["w"] = column(w), d["l"] = column(l);
  d["x"] = column(x), d["y"] = column(y), d["z"] = column(z);
  return d;
}

py::dict read_mot(const std::string& path) {
  auto rows = data::parse_mot(read_file(path), path);
  py::dict d = box_columns(rows, "track_id", [](const auto& r) { return r.track_id; }, nullptr,
                           [](const auto&) { return 0; });
  std::vector<double> conf;
  for (const auto& r : rows) conf.push_back(r.conf);
  d["conf"] = column(conf);
  return d;
}

}  // namespace

void bind_data(py::module_& m) {
  m.def("read_toi", &read_toi, py::arg("path"),
        "TOI annotation file (`frame obj_id x1 y1 x2 y2 label`) -> dict of numpy columns\n"
        "frame, obj_id, x1, y1, x2, y2, label.");
  m.def("read_ohnbar", &read_ohnbar, py::arg("root"), py::arg("drive") = py::none(), py::arg("important_rank") = 2,
        py::arg("merge") = "pchip",
        "Ohn-Bar rankings under root (subject folders S1..S18), merged over subjects as data.ohnbar_merge\n"
        "('pchip' as Ohn-Bar's code, or 'annotated'); label 1 when the merged rank <= important_rank.\n"
        "drive: '0005', or None for every drive. -> dict of columns drive, frame, obj_id, x1, y1, x2, y2, label.");
  m.def("read_oxts", &read_oxts, py::arg("dir"),
        "KITTI raw OXTS of a drive folder (DIR/oxts/data), an oxts folder (DIR/data) or a data folder ->\n"
        "dict of the 30 named columns (lat, lon, ..., wu, ...) and yaw_rate_deg_s (wu in deg/s, + = left).");
  m.def("read_kitti_tracking", &read_kitti_tracking, py::arg("path"),
        "KITTI tracking label_02 file -> dict of columns frame, track_id, type, truncated, occluded, alpha,\n"
        "x1, y1, x2, y2, h, w, l, x, y, z, rotation_y (DontCare rows dropped).");
  m.def("read_mot", &read_mot, py::arg("path"),
        "MOTChallenge boxes -> dict of columns frame (0-based: the file's frame - 1), track_id, x1, y1,\n"
        "x2, y2 (left + width, top + height), conf (rows with conf 0 dropped).");
}

}  // namespace toi::python
