// toi.Tracker, toi.read_detections, toi.track_detections: the online tracker (track/tracker.h)
// over numpy boxes, and the detection readers.
#include <pybind11/stl.h>

#include "bindings.h"
#include "config/experiment.h"
#include "core/error.h"
#include "core/text.h"
#include "data/parsers.h"
#include "numpy_convert.h"
#include "track/tracker.h"

namespace toi::python {

namespace {

// track.* from a config file and "track.key=value" overrides (other sections are refused).
track::TrackConfig track_config(const py::object& config, const std::vector<std::string>& overrides) {
  ExperimentConfig c = config.is_none() ? ExperimentConfig{} : load_config(config.cast<std::string>());
  for (const auto& o : overrides) {
    if (o.rfind("track.", 0) != 0) throw Error("Tracker: overrides are track.* keys, got '" + o + "'");
    apply_override(c, o);
  }
  return c.track;
}

// Columns x1, y1, x2, y2 of `boxes`, added to `d`.
void add_box_columns(py::dict& d, const std::vector<data::Box>& boxes) {
  std::vector<float> x1, y1, x2, y2;
  for (const auto& b : boxes) x1.push_back(b.x1), y1.push_back(b.y1), x2.push_back(b.x2), y2.push_back(b.y2);
  d["x1"] = column(x1), d["y1"] = column(y1), d["x2"] = column(x2), d["y2"] = column(y2);
}

py::dict tracked_columns(const std::vector<track::TrackedObject>& objects) {
  std::vector<int64_t> ids;
  std::vector<data::Box> boxes;
  std::vector<double> scores;
  std::vector<std::string> types;
  for (const auto& o : objects)
    ids.push_back(o.track_id), boxes.push_back(o.box), scores.push_back(o.score), types.push_back(o.type);
  py::dict d;
  d["track_id"] = column(ids);
  add_box_columns(d, boxes);
  d["score"] = column(scores);
  d["type"] = string_column(types);
  return d;
}

// One stream: push a frame's detections, get its tracked boxes.
class PyTracker {
 public:
  PyTracker(const py::object& config, const std::vector<std::string>& overrides)
      : tracker_(track_config(config, overrides)) {}

  py::dict update(const py::handle& boxes, const py::handle& scores, const py::object& types) {
    const auto b = checked_floats(boxes, "boxes", "[N, 4] x1y1x2y2 pixels", {-1, 4});
    const long n = static_cast<long>(b.shape(0));
    const auto s = checked_floats(scores, "scores", "[N] in [0, 1]", {n});
    std::vector<std::string> names;
    if (!types.is_none()) names = types.cast<std::vector<std::string>>();
    if (!names.empty() && static_cast<long>(names.size()) != n)
      throw Error("Tracker.update: types has " + std::to_string(names.size()) + " entries for " +
                  std::to_string(n) + " boxes");
    std::vector<data::Detection> dets(n);
    for (long i = 0; i < n; ++i) {
      dets[i].box = data::Box{static_cast<float>(b.at(i, 0)), static_cast<float>(b.at(i, 1)),
                              static_cast<float>(b.at(i, 2)), static_cast<float>(b.at(i, 3))};
      dets[i].score = s.at(i);
      if (!(dets[i].box.x2 > dets[i].box.x1) || !(dets[i].box.y2 > dets[i].box.y1))
        throw Error("Tracker.update: box " + std::to_string(i) + " has no positive width and height");
      if (!(dets[i].score >= 0 && dets[i].score <= 1))
        throw Error("Tracker.update: score " + std::to_string(i) + " is outside [0, 1]");
      if (!names.empty()) dets[i].type = names[i];
    }
    return tracked_columns(tracker_.update(dets));
  }

  void reset() { tracker_.reset(); }
  int frames() const { return tracker_.frames_seen(); }

 private:
  track::Tracker tracker_;
};

py::dict read_detections(const std::string& path, const std::string& format) {
  std::vector<int64_t> frame;
  std::vector<data::Box> boxes;
  std::vector<double> score;
  std::vector<std::string> types;
  for (const auto& r : data::parse_detections(read_file(path), path, format))
    frame.push_back(r.frame), boxes.push_back(r.box), score.push_back(r.score), types.push_back(r.type);
  py::dict d;
  d["frame"] = column(frame);
  add_box_columns(d, boxes);
  d["score"] = column(score);
  d["type"] = string_column(types);
  return d;
}

py::dict track_detections(const std::string& path, const std::string& format, const py::object& config,
                          const std::vector<std::string>& overrides) {
  const auto dets = data::parse_detections(read_file(path), path, format);
  std::vector<int64_t> frame, ids;
  std::vector<data::Box> boxes;
  std::vector<double> score;
  for (const auto& r : track::track_detections(dets, track_config(config, overrides)))
    frame.push_back(r.frame), ids.push_back(r.track_id), boxes.push_back(r.box), score.push_back(r.conf);
  py::dict d;
  d["frame"] = column(frame);
  d["track_id"] = column(ids);
  add_box_columns(d, boxes);
  d["score"] = column(score);
  return d;
}

}  // namespace

void bind_track(py::module_& m) {
  py::class_<PyTracker>(m, "Tracker",
                        "The online multi-object tracker of `toi track` (ByteTrack association, Kalman filter per\n"
                        "track). Tracker(config=None, overrides=['track.max_lost=20']); update(boxes, scores,\n"
                        "types=None) takes one frame's detections (float [N, 4] x1y1x2y2 pixels, [N] scores in\n"
                        "[0, 1]) and returns that frame's tracked boxes: dict of numpy columns track_id, x1, y1,\n"
                        "x2, y2, score, type. Call it once per frame, also with no boxes (np.zeros((0, 4))).")
      .def(py::init<const py::object&, const std::vector<std::string>&>(), py::arg("config") = py::none(),
           py::arg("overrides") = std::vector<std::string>{})
      .def("update", &PyTracker::update, py::arg("boxes"), py::arg("scores"), py::arg("types") = py::none())
      .def("reset", &PyTracker::reset, "forget every track; ids start again at 1")
      .def_property_readonly("frames", &PyTracker::frames, "frames consumed since the start or reset()");
  m.def("read_detections", &read_detections, py::arg("path"), py::arg("format") = "mot",
        "Detections without ids (MOT det.txt or KITTI + score) as numpy columns frame (0-based), x1, y1,\n"
        "x2, y2, score, type.");
  m.def("track_detections", &track_detections, py::arg("path"), py::arg("format") = "mot",
        py::arg("config") = py::none(), py::arg("overrides") = std::vector<std::string>{},
        "Tracks a whole detections file as `toi track` does: numpy columns frame, track_id, x1, y1, x2, y2, score.");
}

}  // namespace toi::python
