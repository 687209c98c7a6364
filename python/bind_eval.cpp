// toi.average_precision, toi.f1_accuracy, toi.bootstrap_ci: the metrics of `toi eval` on numpy
// arrays (eval/metrics.h, eval/bootstrap.h).
#include "bindings.h"
#include "core/error.h"
#include "eval/bootstrap.h"
#include "eval/metrics.h"
#include "numpy_convert.h"

namespace toi::python {

namespace {

struct ScoresLabels {
  std::vector<double> scores;
  std::vector<int> labels;
};

ScoresLabels scores_labels(const py::handle& scores, const py::handle& labels) {
  const auto s = checked_floats(scores, "scores", "float [n]", {-1});
  const auto l = checked_ints(labels, "labels", "int or bool [n] of 0 / 1", {-1});
  if (s.shape(0) != l.shape(0))
    throw Error("scores and labels: expected the same length, got " + std::to_string(s.shape(0)) + " and " +
                std::to_string(l.shape(0)));
  ScoresLabels out{std::vector<double>(s.data(), s.data() + s.shape(0)), {}};
  for (py::ssize_t i = 0; i < l.shape(0); ++i) {
    const int64_t v = l.data()[i];
    if (v != 0 && v != 1) throw Error("labels: expected 0 or 1, got " + std::to_string(v) + " at index " + std::to_string(i));
    out.labels.push_back(static_cast<int>(v));
  }
  return out;
}

double average_precision(const py::handle& scores, const py::handle& labels) {
  ScoresLabels in = scores_labels(scores, labels);
  py::gil_scoped_release release;
  return eval::average_precision(in.scores, in.labels);
}

py::dict f1_accuracy(const py::handle& scores, const py::handle& labels, double threshold) {
  ScoresLabels in = scores_labels(scores, labels);
  eval::Metrics m;
  {
    py::gil_scoped_release release;
    m = eval::compute_metrics(in.scores, in.labels, threshold);
  }
  py::dict d;
  d["f1"] = m.f1, d["accuracy"] = m.accuracy, d["precision"] = m.precision, d["recall"] = m.recall;
  d["ap"] = m.ap, d["objects"] = m.objects, d["positives"] = m.positives;
  d["tp"] = m.confusion.tp, d["fp"] = m.confusion.fp, d["tn"] = m.confusion.tn, d["fn"] = m.confusion.fn;
  return d;
}

std::vector<eval::ScoredObject> scored_objects(const py::handle& scores, const py::handle& labels,
                                               const py::sequence& drives) {
  ScoresLabels in = scores_labels(scores, labels);
  if (static_cast<size_t>(py::len(drives)) != in.scores.size())
    throw Error("drives: expected one drive id per score (" + std::to_string(in.scores.size()) + "), got " +
                std::to_string(py::len(drives)));
  std::vector<eval::ScoredObject> out(in.scores.size());
  for (size_t i = 0; i < out.size(); ++i) {
    out[i].drive_id = py::str(drives[i]);
    out[i].score = in.scores[i];
    out[i].label = in.labels[i];
  }
  return out;
}

eval::BootstrapOptions options(int resamples, double level, uint64_t seed) {
  if (resamples < 1) throw Error("resamples: expected >= 1, got " + std::to_string(resamples));
  if (!(level > 0 && level < 1)) throw Error("level: expected in (0, 1), got " + std::to_string(level));
  return eval::BootstrapOptions{resamples, level, seed};
}

py::tuple bootstrap_ci(const py::handle& scores, const py::handle& labels, const py::sequence& drives, int resamples,
                       double level, uint64_t seed) {
  const auto objects = scored_objects(scores, labels, drives);
  const auto opts = options(resamples, level, seed);
  eval::Interval ci;
  {
    py::gil_scoped_release release;
    ci = eval::bootstrap_ap_ci(objects, opts);
  }
  return py::make_tuple(ci.lo, ci.hi);
}

py::tuple bootstrap_difference_ci(const py::handle& scores_a, const py::handle& scores_b, const py::handle& labels,
                                  const py::sequence& drives, int resamples, double level, uint64_t seed) {
  const auto a = scored_objects(scores_a, labels, drives), b = scored_objects(scores_b, labels, drives);
  const auto opts = options(resamples, level, seed);
  eval::Interval ci;
  {
    py::gil_scoped_release release;
    ci = eval::bootstrap_ap_difference_ci(a, b, opts);
  }
  return py::make_tuple(ci.lo, ci.hi);
}

}  // namespace

void bind_eval(py::module_& m) {
  m.def("average_precision", &average_precision, py::arg("scores"), py::arg("labels"),
        "Average precision exactly as scikit-learn's average_precision_score (ties form one threshold);\n"
        "NaN without positives. scores: float [n]; labels: 0 / 1 [n].");
  m.def("f1_accuracy", &f1_accuracy, py::arg("scores"), py::arg("labels"), py::arg("threshold") = 0.5,
        "Metrics at a threshold (important when score >= threshold): dict f1, accuracy, precision, recall,\n"
        "ap, objects, positives, tp, fp, tn, fn.");
  m.def("bootstrap_ci", &bootstrap_ci, py::arg("scores"), py::arg("labels"), py::arg("drives"),
        py::arg("resamples") = 1000, py::arg("level") = 0.95, py::arg("seed") = 0,
        "Drive-bootstrap percentile interval (lo, hi) of the pooled AP: each resample draws the drives\n"
        "with replacement and pools their objects. drives: one drive id per score.");
  m.def("bootstrap_difference_ci", &bootstrap_difference_ci, py::arg("scores_a"), py::arg("scores_b"),
        py::arg("labels"), py::arg("drives"), py::arg("resamples") = 1000, py::arg("level") = 0.95,
        py::arg("seed") = 0,
        "Paired drive-bootstrap interval (lo, hi) of AP(a) - AP(b), two models scoring the same objects.");
}

}  // namespace toi::python
