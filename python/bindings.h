#pragma once
// The parts of the `toi` Python module (module.cpp calls each once).
#include <pybind11/pybind11.h>

namespace toi::python {

void bind_data(pybind11::module_& m);   // readers of the real formats (bind_data.cpp)
void bind_eval(pybind11::module_& m);   // metrics and bootstrap intervals (bind_eval.cpp)
void bind_infer(pybind11::module_& m);  // models, streaming, predict (bind_infer.cpp)
void bind_track(pybind11::module_& m);  // the online tracker, detection readers (bind_track.cpp)

}  // namespace toi::python
