# toi_library(NAME SOURCES ... DEPS ... [TORCH])
#   A static library of one module; TORCH adds LibTorch and (optionally) its precompiled header.
function(toi_library name)
  cmake_parse_arguments(ARG "TORCH" "" "SOURCES;DEPS" ${ARGN})
  add_library(${name} STATIC ${ARG_SOURCES})
  target_include_directories(${name} PUBLIC ${CMAKE_SOURCE_DIR}/src)
  target_link_libraries(${name} PUBLIC ${ARG_DEPS} PRIVATE toi_warnings)
  if(ARG_TORCH)
    toi_use_torch(${name})
  endif()
endfunction()

# Links LibTorch into a target and precompiles its umbrella header.
function(toi_use_torch target)
  target_link_libraries(${target} PUBLIC ${TORCH_LIBRARIES})
  target_compile_options(${target} PRIVATE ${TORCH_CXX_FLAGS_LIST})
  if(TOI_USE_PCH)
    target_precompile_headers(${target} PRIVATE <torch/torch.h>)
  endif()
endfunction()

# toi_test(MODULE SOURCES ... DEPS ... [TORCH])
#   One GoogleTest binary per module (test_<module>), registered as two ctest entries:
#   <module>_unit (everything but RealData*) and <module>_realdata (label `realdata`,
#   tests that read ../shared/data and GTEST_SKIP where it is absent).
function(toi_test module)
  cmake_parse_arguments(ARG "TORCH" "" "SOURCES;DEPS" ${ARGN})
  set(exe test_${module})
  add_executable(${exe} ${ARG_SOURCES} ${CMAKE_SOURCE_DIR}/tests/test_main.cpp)
  target_include_directories(${exe} PRIVATE ${CMAKE_SOURCE_DIR}/src ${CMAKE_SOURCE_DIR}/tests)
  target_link_libraries(${exe} PRIVATE ${ARG_DEPS} GTest::gtest GTest::gmock toi_warnings)
  target_compile_definitions(${exe} PRIVATE
    TOI_SHARED_DATA_DIR="${TOI_SHARED_DATA_DIR}" TOI_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
  if(ARG_TORCH)
    toi_use_torch(${exe})
  endif()
  add_test(NAME ${module}_unit COMMAND ${exe} --gtest_filter=-RealData*:*/RealData*)
  set_tests_properties(${module}_unit PROPERTIES LABELS "unit;${module}" TIMEOUT 1200)
  add_test(NAME ${module}_realdata COMMAND ${exe} --gtest_filter=RealData*:*/RealData*)
  set_tests_properties(${module}_realdata PROPERTIES LABELS "realdata;${module}" TIMEOUT 1200)
endfunction()
