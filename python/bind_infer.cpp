// toi.load_run, toi.init_model, toi.StreamingEstimator, toi.predict_drive, toi.read_png: the
// model and inference (infer/run.h, infer/streaming_estimator.h, infer/predict.h).
#include <pybind11/stl.h>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <memory>
#include <mutex>

#include "bindings.h"
#include "config/experiment.h"
#include "core/error.h"
#include "core/fs.h"
#include "infer/run.h"
#include "infer/streaming_estimator.h"
#include "numpy_convert.h"
#include "prep/lanes.h"
#include "prep/semantic.h"

namespace toi::python {

namespace {

// A loaded model, shared by the estimators made from it.
struct Model {
  std::shared_ptr<infer::LoadedModel> loaded;
};

void set_threads(const ExperimentConfig& config) { at::set_num_threads(std::max(1, config.train.threads)); }

Model load_run(const std::string& path, const std::vector<std::string>& overrides) {
  if (path.empty()) throw Error("load_run: expected a run folder of `toi train` (use init_model for random weights)");
  auto loaded = std::make_shared<infer::LoadedModel>();
  {
    py::gil_scoped_release release;
    *loaded = infer::load_model(path, ExperimentConfig{}, overrides);
  }
  return Model{loaded};
}

Model init_model(py::object config, const std::vector<std::string>& overrides) {
  const ExperimentConfig base = config.is_none() ? ExperimentConfig{} : load_config(config.cast<std::string>());
  auto loaded = std::make_shared<infer::LoadedModel>();
  {
    py::gil_scoped_release release;
    *loaded = infer::load_model("", base, overrides);
  }
  return Model{loaded};
}

int64_t parameter_count(const Model& m) {
  if (!m.loaded->net) return 0;
  int64_t n = 0;
  for (const auto& p : m.loaded->net->parameters()) n += p.numel();
  return n;
}

// Python-side inputs of one push, checked, as the estimator's StreamFrame.
// Objects' contributions as float [N, K] (NaN where an object has none).
py::array_t<float> contribution_matrix(const std::vector<infer::ObjectScore>& objects, size_t k) {
  py::array_t<float> out({static_cast<py::ssize_t>(objects.size()), static_cast<py::ssize_t>(k)});
  float* p = out.mutable_data();
  for (const auto& o : objects)
    for (size_t j = 0; j < k; ++j) *p++ = j < o.contributions.size() ? o.contributions[j] : NAN;
  return out;
}

class Estimator {
 public:
  explicit Estimator(const Model& model) : model_(model) {
    const auto& m = *model.loaded;
    if (m.box_baseline)
      throw Error("StreamingEstimator: model.kind=" + m.config.model.kind +
                  " is a box-level baseline (no network to stream): use predict_drive");
    set_threads(m.config);
    estimator_ = infer::make_estimator(m);
  }

  py::dict push(const py::handle& rgb, const py::handle& boxes, const py::handle& track_ids, double yaw_rate,
                const py::object& semantic, const py::object& lanes) {
    const auto image = checked<uint8_t>(rgb, "rgb", "uint8 [H, W, 3] RGB", {-1, -1, 3});
    const auto b = checked_floats(boxes, "boxes", "float [N, 4] (x1, y1, x2, y2 pixels)", {-1, 4});
    const auto ids = checked_ints(track_ids, "track_ids", "int [N] (one per box)", {b.shape(0)});
    infer::StreamFrame frame;
    frame.rgb = mat_view(image);
    for (py::ssize_t i = 0; i < b.shape(0); ++i) {
      const double* r = b.data() + 4 * i;
      frame.objects.push_back(infer::TrackedBox{static_cast<int>(ids.data()[i]),
                                                data::Box{float(r[0]), float(r[1]), float(r[2]), float(r[3])}, -1});
    }
    frame.yaw_rate_deg_s = yaw_rate;
    py::array_t<uint8_t> semantic_array;  // keeps a converted copy alive during push
    if (!semantic.is_none()) frame.semantic = semantic_image(semantic, image, semantic_array);
    if (!lanes.is_none()) frame.lanes = frame_lanes(lanes, frame.rgb);
    infer::FrameResult r;
    {
      py::gil_scoped_release release;
      std::lock_guard<std::mutex> lock(mutex_);
      r = estimator_->push(frame);
    }
    return result_dict(r);
  }

  void reset() {
    std::lock_guard<std::mutex> lock(mutex_);
    estimator_->reset();
  }
  int frames_pushed() const { return estimator_->frames_pushed(); }
  bool needs_semantic() const { return estimator_->needs_semantic(); }

  py::dict last_times() const {
    const auto& t = estimator_->last_times();
    py::dict d;
    for (const auto& [name, field] : infer::stage_ms_fields()) d[name] = t.*field;
    d["objects"] = t.objects;
    return d;
  }

 private:
  // G: uint8 [H, W] train ids at the frame's size (coloured and resized as `toi predict` does),
  // or uint8 [S, S, 3] palette image at the model's input size.
  cv::Mat semantic_image(const py::object& semantic, const py::array_t<uint8_t>& rgb, py::array_t<uint8_t>& keep) {
    const int s = model_.loaded->config.prep.input_size;
    if (py::isinstance<py::array>(semantic) && py::reinterpret_borrow<py::array>(semantic).ndim() == 3) {
      keep = checked<uint8_t>(semantic, "semantic", "uint8 [S, S, 3] palette image at prep.input_size", {s, s, 3});
      return mat_view(keep);
    }
    keep = checked<uint8_t>(semantic, "semantic", "uint8 [H, W] train ids at the frame's size",
                            {rgb.shape(0), rgb.shape(1)});
    cv::Mat coloured = prep::colour_labels(mat_view(keep), "semantic"), out;
    cv::resize(coloured, out, cv::Size(s, s), 0, 0, cv::INTER_NEAREST);
    return out;
  }

  // L: a list of float [K, 2] arrays (x, y pixels, K >= 2), as CULane lines.
  prep::FrameLanes frame_lanes(const py::object& lanes, const cv::Mat& rgb) {
    if (!py::isinstance<py::sequence>(lanes)) throw Error("lanes: expected a list of float [K, 2] arrays");
    std::vector<data::Lane> list;
    for (const auto& item : py::reinterpret_borrow<py::sequence>(lanes)) {
      const auto a = checked_floats(item, "lanes[i]", "float [K, 2] (x, y pixels)", {-1, 2});
      if (a.shape(0) < 2) throw Error("lanes[i]: expected at least 2 points, got " + std::to_string(a.shape(0)));
      data::Lane lane;
      for (py::ssize_t k = 0; k < a.shape(0); ++k)
        lane.points.emplace_back(float(a.data()[2 * k]), float(a.data()[2 * k + 1]));
      list.push_back(std::move(lane));
    }
    return prep::lanes_from_culane(list, rgb.cols, rgb.rows, model_.loaded->config.prep.lane);
  }

  static py::dict result_dict(const infer::FrameResult& r) {
    std::vector<int64_t> ids;
    std::vector<float> score, gate_p, gate_pc;
    std::vector<bool> important;
    py::array_t<float> box({static_cast<py::ssize_t>(r.objects.size()), py::ssize_t{4}});
    float* bp = box.mutable_data();
    for (const auto& o : r.objects) {
      ids.push_back(o.track_id);
      score.push_back(o.score);
      important.push_back(o.important);
      gate_p.push_back(o.gate_p < 0 ? NAN : o.gate_p);
      gate_pc.push_back(o.gate_pc < 0 ? NAN : o.gate_pc);
      *bp++ = o.box.x1, *bp++ = o.box.y1, *bp++ = o.box.x2, *bp++ = o.box.y2;
    }
    py::dict d;
    d["frame"] = r.frame;
    d["yaw_rate_deg_s"] = r.yaw_rate_deg_s;
    d["intention"] = infer::intention_name(r.intention);
    d["track_id"] = column(ids);
    d["box"] = box;
    d["score"] = column(score);
    d["important"] = bool_column(important);
    d["gate_p"] = column(gate_p);
    d["gate_pc"] = column(gate_pc);
    d["skipped_tracks"] = column(std::vector<int64_t>(r.skipped_tracks.begin(), r.skipped_tracks.end()));
    std::vector<std::string> reason;
    for (const auto& o : r.objects) reason.push_back(o.reason);
    d["reason"] = string_column(reason);
    d["reason_names"] = r.reason_names;
    d["contributions"] = contribution_matrix(r.objects, r.reason_names.size());
    return d;
  }

  Model model_;
  std::unique_ptr<infer::StreamingEstimator> estimator_;
  std::mutex mutex_;
};

// Every (frame, object) of a predict run as numpy columns: the JSONL fields, with each
// contribution as a column contrib_<name> (docs/reasons.md).
py::dict prediction_columns(const std::vector<infer::FrameResult>& frames) {
  std::vector<int64_t> frame, obj_id, label;
  std::vector<float> x1, y1, x2, y2, score, gate_p, gate_pc;
  std::vector<double> yaw;
  std::vector<std::string> intention;
  std::vector<bool> important;
  for (const auto& f : frames)
    for (const auto& o : f.objects) {
      frame.push_back(f.frame), obj_id.push_back(o.track_id), label.push_back(o.label);
      x1.push_back(o.box.x1), y1.push_back(o.box.y1), x2.push_back(o.box.x2), y2.push_back(o.box.y2);
      score.push_back(o.score), important.push_back(o.important);
      gate_p.push_back(o.gate_p < 0 ? NAN : o.gate_p), gate_pc.push_back(o.gate_pc < 0 ? NAN : o.gate_pc);
      yaw.push_back(f.yaw_rate_deg_s), intention.push_back(infer::intention_name(f.intention));
    }
  py::dict d;
  d["frame"] = column(frame), d["obj_id"] = column(obj_id);
  d["x1"] = column(x1), d["y1"] = column(y1), d["x2"] = column(x2), d["y2"] = column(y2);
  d["score"] = column(score);
  d["important"] = bool_column(important);
  d["gate_p"] = column(gate_p), d["gate_pc"] = column(gate_pc);
  d["intention"] = string_column(intention);
  d["yaw_rate_deg_s"] = column(yaw);
  d["label"] = column(label);
  std::vector<std::string> reason;
  std::vector<std::string> names;
  for (const auto& f : frames)
    if (names.empty()) names = f.reason_names;
  std::vector<std::vector<float>> contrib(names.size());
  for (const auto& f : frames)
    for (const auto& o : f.objects) {
      reason.push_back(o.reason);
      for (size_t k = 0; k < names.size(); ++k) contrib[k].push_back(k < o.contributions.size() ? o.contributions[k] : NAN);
    }
  d["reason"] = string_column(reason);
  for (size_t k = 0; k < names.size(); ++k) d[py::str("contrib_" + names[k])] = column(contrib[k]);
  return d;
}

std::string optional_path(const py::object& o) { return o.is_none() ? std::string() : py::str(o).cast<std::string>(); }

py::dict predict_drive(const py::object& run, const py::object& raw_dir, const std::string& boxes_file,
                       const py::object& out_dir, const py::object& video, const std::string& format,
                       const py::object& oxts, const py::object& yaw_csv, bool yaw_from_video, const py::object& calib,
                       double focal, const py::object& video_out, bool progress) {
  Model model = py::isinstance<Model>(run) ? run.cast<Model>() : load_run(py::str(run), {});
  infer::PredictRequest req;
  req.drive_dir = optional_path(raw_dir);
  req.video_in = optional_path(video);
  req.boxes_file = boxes_file;
  req.boxes_format = format;
  req.yaw = infer::YawRequest{optional_path(oxts), optional_path(yaw_csv), yaw_from_video, optional_path(calib), focal};
  req.out_dir = optional_path(out_dir);
  req.video_out = optional_path(video_out);
  req.progress = progress;
  req.keep_results = true;
  infer::PredictSummary s;
  {
    py::gil_scoped_release release;
    set_threads(model.loaded->config);
    s = infer::predict(req, *model.loaded);
  }
  return prediction_columns(s.results);
}

py::array_t<uint8_t> read_png(const std::string& path) {
  if (!file_exists(path)) throw Error(path, 0, "image not found");
  cv::Mat m = cv::imread(path, cv::IMREAD_UNCHANGED);
  if (m.empty()) throw Error(path, 0, "cannot decode this image");
  if (m.depth() != CV_8U) throw Error(path, 0, "expected an 8-bit image");
  if (m.channels() == 4) cv::cvtColor(m, m, cv::COLOR_BGRA2RGB);
  else if (m.channels() == 3) cv::cvtColor(m, m, cv::COLOR_BGR2RGB);
  return to_array(m);
}

}  // namespace

void bind_infer(py::module_& m) {
  py::class_<Model>(m, "Model", "A model ready for inference: a trained run or randomly initialised weights.")
      .def_property_readonly("config", [](const Model& s) { return yaml_to_python(to_yaml(s.loaded->config)); },
                             "the resolved config as a dict")
      .def_property_readonly("kind", [](const Model& s) { return s.loaded->config.model.kind; })
      .def_property_readonly("run_dir", [](const Model& s) { return s.loaded->run_dir; })
      .def_property_readonly("checkpoint", [](const Model& s) { return s.loaded->checkpoint; })
      .def_property_readonly("parameters", &parameter_count, "number of weights (0 for a box-level baseline)")
      .def_property_readonly(
          "calibration",
          [](const Model& s) { return s.loaded->calibration ? s.loaded->calibration->method : std::string("none"); },
          "the score calibration its scores go through (eval.calibration: none | platt | isotonic;\n"
          "RUN/score_calibration.json), in predict_drive and StreamingEstimator.push alike")
      .def("__repr__", [](const Model& s) {
        return "<toi.Model " + s.loaded->config.name + " kind=" + s.loaded->config.model.kind +
               (s.loaded->run_dir.empty() ? " random weights>" : " run=" + s.loaded->run_dir + ">");
      });
  m.def("load_run", &load_run, py::arg("path"), py::arg("overrides") = std::vector<std::string>{},
        "A `toi train` run folder (config.yaml + checkpoint.pt, or model.json of a box-level baseline) ->\n"
        "Model. overrides: 'section.key=value' strings applied over the run's config.");
  m.def("init_model", &init_model, py::arg("config") = py::none(), py::arg("overrides") = std::vector<std::string>{},
        "A randomly initialised model (seeded by train.seed, as `toi predict` without --run) of a YAML\n"
        "config file (None: the built-in defaults) with 'section.key=value' overrides.");

  py::class_<Estimator>(m, "StreamingEstimator",
                        "Importance of every object of a live stream, one frame at a time (equal to the\n"
                        "from-scratch clip model). The GIL is released while the model runs.")
      .def(py::init<const Model&>(), py::arg("model"))
      .def("push", &Estimator::push, py::arg("rgb"), py::arg("boxes"), py::arg("track_ids"),
           py::arg("yaw_rate_deg_s") = 0.0, py::arg("semantic") = py::none(), py::arg("lanes") = py::none(),
           "Scores the next frame. rgb: uint8 [H, W, 3]; boxes: float [N, 4] x1 y1 x2 y2 pixels;\n"
           "track_ids: int [N], unique in the frame; yaw_rate_deg_s: + = turning left; semantic: uint8\n"
           "[H, W] Cityscapes train ids (or [S, S, 3] palette image), required when the model uses\n"
           "semantics; lanes: list of float [K, 2] lane polylines in pixels (None: the built-in detector).\n"
           "-> dict frame, yaw_rate_deg_s, intention, track_id [N], box [N, 4], score [N], important [N],\n"
           "gate_p [N], gate_pc [N] (NaN without a TRG gate), skipped_tracks.")
      .def("reset", &Estimator::reset, "forget the stream: the next push is frame 0")
      .def_property_readonly("frames_pushed", &Estimator::frames_pushed)
      .def_property_readonly("needs_semantic", &Estimator::needs_semantic)
      .def_property_readonly("last_times", &Estimator::last_times, "stage times (ms) of the last push");

  m.def("predict_drive", &predict_drive, py::arg("run"), py::arg("raw_dir") = py::none(), py::arg("boxes_file"),
        py::arg("out_dir") = py::none(), py::kw_only(), py::arg("video") = py::none(), py::arg("format") = "toi",
        py::arg("oxts") = py::none(), py::arg("yaw_csv") = py::none(), py::arg("yaw_from_video") = false,
        py::arg("calib") = py::none(), py::arg("focal") = 0.0, py::arg("video_out") = py::none(),
        py::arg("progress") = false,
        "`toi predict` on one drive: run (a Model or a run folder), frames from raw_dir (KITTI drive folder)\n"
        "or video=FILE, boxes_file in format toi | kitti-tracking | mot. Writes the JSONL/CSV/PNG/config\n"
        "into out_dir when given. -> dict of numpy columns frame, obj_id, x1, y1, x2, y2, score, important,\n"
        "gate_p, gate_pc, intention, yaw_rate_deg_s, label (-1 when the boxes have none).");
  m.def("read_png", &read_png, py::arg("path"),
        "An 8-bit PNG -> uint8 [H, W, 3] RGB, or [H, W] for a one-channel image (e.g. semantic train ids).");
}

}  // namespace toi::python
