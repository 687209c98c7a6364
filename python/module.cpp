// The `toi` Python module: numpy in, numpy out, the GIL released during model work, toi::Error
// raised as toi.Error (a RuntimeError) with the same message.
#include <pybind11/pybind11.h>

#include "bindings.h"
#include "core/error.h"

PYBIND11_MODULE(toi, m) {
  m.doc() = "toi: on-road object importance estimation (readers, metrics, models, streaming, predict)";
  m.attr("__version__") = TOI_VERSION;
  pybind11::register_exception<toi::Error>(m, "Error", PyExc_RuntimeError);
  toi::python::bind_data(m);
  toi::python::bind_eval(m);
  toi::python::bind_infer(m);
  toi::python::bind_track(m);
}
