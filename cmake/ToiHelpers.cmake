# Compile time (docs/build.md): nearly all of it is LibTorch's headers, so
#   - <torch/torch.h> is precompiled once, by toi_torch_pch, and every LibTorch target reuses
#     that one header (REUSE_FROM; same flags everywhere, position-independent code throughout);
#   - with TOI_UNITY (default ON) each target compiles its sources in a few unity batches, so the
#     headers are read once per batch instead of once per file.

# toi_unity(TARGET): unity batches of TOI_UNITY_BATCH sources, when TOI_UNITY is on.
function(toi_unity target)
  if(TOI_UNITY)
    set_target_properties(${target} PROPERTIES UNITY_BUILD ON UNITY_BUILD_BATCH_SIZE ${TOI_UNITY_BATCH})
  endif()
endfunction()

# toi_library(NAME SOURCES ... DEPS ... [TORCH])
#   A static library of one module; TORCH adds LibTorch and the shared precompiled header.
function(toi_library name)
  cmake_parse_arguments(ARG "TORCH" "" "SOURCES;DEPS" ${ARGN})
  add_library(${name} STATIC ${ARG_SOURCES})
  string(REGEX REPLACE "^toi_" "" short ${name})  # exported as toi::<module>: toi::infer, ...
  set_target_properties(${name} PROPERTIES EXPORT_NAME ${short})
  add_library(toi::${short} ALIAS ${name})
  target_include_directories(${name} PUBLIC $<BUILD_INTERFACE:${CMAKE_SOURCE_DIR}/src>
                                            $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}/toi>)
  target_link_libraries(${name} PUBLIC ${ARG_DEPS} PRIVATE $<BUILD_INTERFACE:toi_warnings>)
  toi_unity(${name})
  if(ARG_TORCH)
    toi_use_torch(${name})
  endif()
  set_property(GLOBAL APPEND PROPERTY TOI_LIBRARIES ${name})
endfunction()

# The one precompiled <torch/torch.h> (an object library of one empty source).
function(toi_torch_pch_target)
  if(NOT TOI_USE_PCH OR TARGET toi_torch_pch)
    return()
  endif()
  file(WRITE ${CMAKE_BINARY_DIR}/toi_torch_pch.cpp "// the translation unit of the shared precompiled header\n")
  add_library(toi_torch_pch OBJECT ${CMAKE_BINARY_DIR}/toi_torch_pch.cpp)
  target_link_libraries(toi_torch_pch PRIVATE ${TORCH_LIBRARIES} OpenMP::OpenMP_CXX toi_warnings)
  target_compile_options(toi_torch_pch PRIVATE ${TORCH_CXX_FLAGS_LIST})
  target_precompile_headers(toi_torch_pch PRIVATE <torch/torch.h>)
endfunction()

# Links LibTorch into a target and gives it the shared precompiled header.
function(toi_use_torch target)
  target_link_libraries(${target} PUBLIC ${TORCH_LIBRARIES} OpenMP::OpenMP_CXX)
  target_compile_options(${target} PRIVATE ${TORCH_CXX_FLAGS_LIST})
  if(TOI_USE_PCH)
    toi_torch_pch_target()
    target_precompile_headers(${target} REUSE_FROM toi_torch_pch)
    target_compile_options(${target} PRIVATE -Werror=invalid-pch)  # never silently parse it again
    # GCC accepts a precompiled header only with the -fpic / -fpie setting it was made with:
    # executables compile as -fPIC too (and still link as PIE).
    get_target_property(type ${target} TYPE)
    if(type STREQUAL "EXECUTABLE")
      target_compile_options(${target} PRIVATE -fPIC)
    endif()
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
  toi_unity(${exe})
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
