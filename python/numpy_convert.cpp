#include "numpy_convert.h"

#include <yaml-cpp/yaml.h>

#include <cstring>

#include "core/error.h"

namespace toi::python {

namespace {

std::string shape_text(const py::array& a) {
  std::string out = "[";
  for (py::ssize_t i = 0; i < a.ndim(); ++i) out += (i ? ", " : "") + std::to_string(a.shape(i));
  return out + "]";
}

// The array behind `h`: a numpy array as it is, any other array-like (a list, a tuple, nested
// lists) through numpy.asarray, as numpy and scikit-learn take them; a toi::Error naming `what`
// and `layout` when numpy cannot make an array of it.
py::array as_array(const py::handle& h, const char* what, const char* layout) {
  if (py::isinstance<py::array>(h)) return py::reinterpret_borrow<py::array>(h);
  try {
    return py::module_::import("numpy").attr("asarray")(h);
  } catch (const py::error_already_set& e) {
    throw Error(std::string(what) + ": expected an array-like " + layout + ", got " +
                std::string(py::str(h.get_type().attr("__name__"))) + " (" + e.what() + ")");
  }
}

void check_kind(const py::array& a, const std::string& kinds, int itemsize, const char* what, const char* layout) {
  const char kind = a.dtype().kind();
  if (kinds.find(kind) == std::string::npos || (itemsize > 0 && a.itemsize() != itemsize))
    throw Error(std::string(what) + ": expected " + layout + ", got " + std::string(py::str(a.dtype())) + " " +
                shape_text(a));
}

void check_shape(const py::array& a, const std::vector<long>& shape, const char* what, const char* layout) {
  bool ok = a.ndim() == static_cast<py::ssize_t>(shape.size());
  for (size_t i = 0; ok && i < shape.size(); ++i) ok = shape[i] < 0 || a.shape(i) == shape[i];
  if (!ok)
    throw Error(std::string(what) + ": expected " + layout + ", got " + std::string(py::str(a.dtype())) + " " +
                shape_text(a));
}

template <class T>
py::array_t<T> converted(const py::array& a) {
  return py::array_t<T, py::array::c_style | py::array::forcecast>::ensure(a);
}

py::object scalar(const YAML::Node& node) {
  const std::string s = node.Scalar();
  if (node.Tag() == "!") return py::str(s);  // quoted
  if (s == "true" || s == "false") return py::bool_(s == "true");
  char* end = nullptr;
  const long long i = std::strtoll(s.c_str(), &end, 10);
  if (!s.empty() && *end == '\0') return py::int_(i);
  const double d = std::strtod(s.c_str(), &end);
  if (!s.empty() && *end == '\0') return py::float_(d);
  return py::str(s);
}

py::object node_to_python(const YAML::Node& node) {
  if (node.IsMap()) {
    py::dict d;
    for (const auto& kv : node) d[py::str(kv.first.as<std::string>())] = node_to_python(kv.second);
    return std::move(d);
  }
  if (node.IsSequence()) {
    py::list l;
    for (const auto& item : node) l.append(node_to_python(item));
    return std::move(l);
  }
  if (node.IsNull()) return py::none();
  return scalar(node);
}

}  // namespace

template <class T>
py::array_t<T> checked(const py::handle& h, const char* what, const char* layout, std::vector<long> shape) {
  const py::array a = as_array(h, what, layout);
  const char kind = py::dtype::of<T>().kind();
  check_kind(a, std::string(1, kind), sizeof(T), what, layout);
  check_shape(a, shape, what, layout);
  return converted<T>(a);
}
template py::array_t<uint8_t> checked<uint8_t>(const py::handle&, const char*, const char*, std::vector<long>);

py::array_t<double> checked_floats(const py::handle& h, const char* what, const char* layout, std::vector<long> shape) {
  const py::array a = as_array(h, what, layout);
  check_kind(a, "fiub", 0, what, layout);  // integers are exact floats (a list of 0 / 1 scores)
  check_shape(a, shape, what, layout);
  return converted<double>(a);
}

py::array_t<int64_t> checked_ints(const py::handle& h, const char* what, const char* layout, std::vector<long> shape) {
  const py::array a = as_array(h, what, layout);
  check_kind(a, "iub", 0, what, layout);
  check_shape(a, shape, what, layout);
  return converted<int64_t>(a);
}

cv::Mat mat_view(const py::array_t<uint8_t>& image) {
  const int rows = static_cast<int>(image.shape(0)), cols = static_cast<int>(image.shape(1));
  const int channels = image.ndim() == 3 ? static_cast<int>(image.shape(2)) : 1;
  return cv::Mat(rows, cols, CV_8UC(channels), const_cast<uint8_t*>(image.data()));
}

py::array_t<uint8_t> to_array(const cv::Mat& image) {
  cv::Mat m = image.isContinuous() ? image : image.clone();
  std::vector<py::ssize_t> shape = {m.rows, m.cols};
  if (m.channels() > 1) shape.push_back(m.channels());
  py::array_t<uint8_t> out(shape);
  std::memcpy(out.mutable_data(), m.data, m.total() * m.elemSize());
  return out;
}

py::array_t<bool> bool_column(const std::vector<bool>& values) {
  py::array_t<bool> out(static_cast<py::ssize_t>(values.size()));
  for (size_t i = 0; i < values.size(); ++i) out.mutable_data()[i] = values[i];
  return out;
}

py::object string_column(const std::vector<std::string>& values) {
  py::list l;
  for (const auto& v : values) l.append(py::str(v));
  return py::module_::import("numpy").attr("array")(l, py::arg("dtype") = "U");
}

py::object yaml_to_python(const std::string& yaml_text) { return node_to_python(YAML::Load(yaml_text)); }

}  // namespace toi::python
