# The `toi` Python module (pybind11): one shared library build/python/toi.cpython-*.so.
#   PYTHONPATH=build/python /usr/bin/python3 -c "import toi"
# `cmake --install` puts it into PREFIX/lib/python3/dist-packages (Debian's, under /usr).
pybind11_add_module(toi_python MODULE
  module.cpp
  numpy_convert.cpp
  bind_data.cpp
  bind_eval.cpp
  bind_infer.cpp
  bind_track.cpp)
set_target_properties(toi_python PROPERTIES
  OUTPUT_NAME toi
  LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/python)
target_include_directories(toi_python PRIVATE ${CMAKE_SOURCE_DIR}/src)
target_link_libraries(toi_python PRIVATE toi_infer toi_track toi_eval toi_data toi_config yaml-cpp toi_warnings)
target_compile_definitions(toi_python PRIVATE TOI_VERSION="${PROJECT_VERSION}")
toi_use_torch(toi_python)
toi_unity(toi_python)
# Debian's dist-packages (/usr/lib/python3/dist-packages), relative to the install prefix.
set(TOI_PYTHON_DIR lib/python3/dist-packages CACHE STRING "Where the Python module installs, under the prefix")
install(TARGETS toi_python LIBRARY DESTINATION ${TOI_PYTHON_DIR})
