# tests of python/ (the `toi` module), run with the interpreter the module was built for.
add_test(NAME python_unit COMMAND ${Python_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/test_toi.py)
set_tests_properties(python_unit PROPERTIES
  LABELS "unit;python"
  TIMEOUT 600
  ENVIRONMENT "PYTHONPATH=${CMAKE_BINARY_DIR}/python;TOI_BIN=$<TARGET_FILE:toi>;TOI_SOURCE_DIR=${CMAKE_SOURCE_DIR}")
