#pragma once
// numpy <-> C++ for the `toi` Python module: checked views of input arrays (dtype and shape
// named in the error) and dicts of numpy columns for tables.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include <opencv2/core.hpp>

#include <string>
#include <vector>

namespace toi::python {

namespace py = pybind11;

// `what` (a numpy array, or any array-like numpy.asarray takes: a list, a tuple, nested lists)
// must have numpy's dtype `T` exactly (no silent cast) and `ndim` dimensions; sizes of
// `shape` that are >= 0 must match. Throws toi::Error "rgb: expected uint8 [H, W, 3], got
// float64 [375, 1242, 3]" otherwise. `layout` describes the expected shape in the message.
template <class T>
py::array_t<T> checked(const py::handle& array, const char* what, const char* layout, std::vector<long> shape);

// Same, for any real dtype (float32, float64, integers, bool), converted to float64.
py::array_t<double> checked_floats(const py::handle& array, const char* what, const char* layout,
                                   std::vector<long> shape);
// Same, for any integer or bool dtype, converted to int64.
py::array_t<int64_t> checked_ints(const py::handle& array, const char* what, const char* layout,
                                  std::vector<long> shape);

// A C-contiguous uint8 image [H, W, C] or [H, W] as a cv::Mat sharing its memory (no copy;
// valid while the array lives).
cv::Mat mat_view(const py::array_t<uint8_t>& image);
// A cv::Mat (CV_8UC1 or CV_8UC3) as a new uint8 array [H, W] or [H, W, 3].
py::array_t<uint8_t> to_array(const cv::Mat& image);

// A numpy column from a vector (copied once into numpy-owned memory).
template <class T>
py::array_t<T> column(const std::vector<T>& values) {
  py::array_t<T> out(static_cast<py::ssize_t>(values.size()));
  std::copy(values.begin(), values.end(), out.mutable_data());
  return out;
}
// A numpy bool column (std::vector<bool> has no data() to copy from).
py::array_t<bool> bool_column(const std::vector<bool>& values);
// A numpy array of Python strings (dtype object would be awkward; this is numpy's str dtype).
py::object string_column(const std::vector<std::string>& values);

// YAML text -> nested dicts of int, float, bool and str (the resolved config as a dict).
py::object yaml_to_python(const std::string& yaml_text);

}  // namespace toi::python
