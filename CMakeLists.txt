cmake_minimum_required(VERSION 3.18)
project(toi VERSION 0.1.0 LANGUAGES CXX)

# ---- options ---------------------------------------------------------------
option(TOI_BUILD_TESTS "Build the GoogleTest suites" ON)
option(TOI_BUILD_BENCH "Build the Google Benchmark programs" ON)
option(TOI_USE_PCH "Precompile the LibTorch headers once, shared by every LibTorch target" ON)
option(TOI_UNITY "Unity builds: each target's sources in a few batches (a cold build in minutes)" ON)
set(TOI_UNITY_BATCH 8 CACHE STRING "Sources per unity batch")
option(TOI_WERROR "Treat warnings as errors" OFF)
option(TOI_SANITIZE "Build with AddressSanitizer + UndefinedBehaviorSanitizer" OFF)
option(TOI_FUZZ "Build the libFuzzer targets in fuzz/ (clang only)" OFF)
option(TOI_BUILD_PYTHON "Build the `toi` Python module (pybind11)" ON)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
include(GNUInstallDirs)
# Installed under /usr unless told otherwise (the Debian layout; the Python module then lands in
# Debian's own dist-packages).
if(CMAKE_INSTALL_PREFIX_INITIALIZED_TO_DEFAULT)
  set(CMAKE_INSTALL_PREFIX /usr CACHE PATH "Install prefix" FORCE)
endif()
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "" FORCE)
endif()

# ---- dependencies (all from Debian bookworm) --------------------------------
find_package(Torch REQUIRED)
# LibTorch's at::parallel_for is an OpenMP pragma in its own headers: code of ours that calls it
# runs serially unless it is compiled with -fopenmp too (the runtime, libgomp, is LibTorch's).
find_package(OpenMP REQUIRED COMPONENTS CXX)
separate_arguments(TORCH_CXX_FLAGS_LIST UNIX_COMMAND "${OpenMP_CXX_FLAGS}")
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs video videoio optflow calib3d saliency dnn)
find_package(CLI11 REQUIRED)
find_package(spdlog REQUIRED)
find_package(fmt REQUIRED)
find_package(nlohmann_json REQUIRED)
find_package(yaml-cpp REQUIRED)
find_package(ZLIB REQUIRED)
find_package(Threads REQUIRED)
# XGBoost's C API (Debian libxgboost-dev): header + library. Its CMake package also checks for
# the `xgboost` program, which the -dev package does not ship, so it is found by hand.
find_path(XGBOOST_INCLUDE_DIR xgboost/c_api.h REQUIRED)
find_library(XGBOOST_LIBRARY NAMES xgboost REQUIRED)
add_library(toi_xgboost INTERFACE)
target_include_directories(toi_xgboost SYSTEM INTERFACE ${XGBOOST_INCLUDE_DIR})
target_link_libraries(toi_xgboost INTERFACE ${XGBOOST_LIBRARY})

# Gloo (Debian libgloo-dev): c10d's ProcessGroupGloo (inside libtorch_cpu) needs its headers;
# the library is linked as well, for the symbols the headers reference.
find_path(GLOO_INCLUDE_DIR gloo/context.h REQUIRED)
find_library(GLOO_LIBRARY NAMES gloo REQUIRED)
add_library(toi_gloo INTERFACE)
target_include_directories(toi_gloo SYSTEM INTERFACE ${GLOO_INCLUDE_DIR})
target_link_libraries(toi_gloo INTERFACE ${GLOO_LIBRARY})

# LibTorch's exported flags carry -D_GLIBCXX_USE_CXX11_ABI; keep them on torch targets only.
add_library(toi_warnings INTERFACE)
target_compile_options(toi_warnings INTERFACE -Wall -Wextra -Wno-unused-parameter)
if(TOI_WERROR)
  target_compile_options(toi_warnings INTERFACE -Werror)
endif()
if(TOI_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()

# Where the project's real sample data lives (CI lays ../shared beside the checkout).
set(TOI_SHARED_DATA_DIR "${CMAKE_SOURCE_DIR}/../shared/data" CACHE PATH "Real sample data (../shared/data)")

include(cmake/ToiHelpers.cmake)

# The commit the binaries are built from (TOI_BUILD_COMMIT in toi_build_commit.h), regenerated
# at every build: what `toi bench` and the benchmark programs record, whichever tree they run in.
set(TOI_GENERATED_DIR "${CMAKE_BINARY_DIR}/generated")
add_custom_target(toi_build_commit
  COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${CMAKE_SOURCE_DIR} -DOUT=${TOI_GENERATED_DIR}/toi_build_commit.h
          -P ${CMAKE_SOURCE_DIR}/cmake/ToiBuildCommit.cmake
  BYPRODUCTS ${TOI_GENERATED_DIR}/toi_build_commit.h
  VERBATIM)
# toi_use_build_commit(TARGET): TARGET's sources may include "toi_build_commit.h".
function(toi_use_build_commit target)
  target_include_directories(${target} PRIVATE ${TOI_GENERATED_DIR})
  add_dependencies(${target} toi_build_commit)
endfunction()

# ---- modules: dependencies run one way ---------------------------------------
#   core  <- eval (std only; nlohmann_json for the score calibration file)
#   core  <- data <- synth, prep (OpenCV, no LibTorch)
#   data  <- track (the online tracker: std, core's assignment, data's boxes)
#   data  <- baselines (box-level baselines: std, nlohmann_json, XGBoost; no LibTorch, no OpenCV)
#   data  <- detect (an ONNX object detector through OpenCV DNN, no LibTorch)
#   model (LibTorch, no OpenCV)
#   config (YAML <-> every module's config struct)
#   run (a trained run folder: batches, scoring of every kind) <- train, infer (side by side)
#   apps/ only parse arguments.
add_subdirectory(src/core)
add_subdirectory(src/eval)
add_subdirectory(src/data)
add_subdirectory(src/track)
add_subdirectory(src/baselines)
add_subdirectory(src/synth)
add_subdirectory(src/detect)
add_subdirectory(src/prep)
add_subdirectory(src/model)
add_subdirectory(src/config)
add_subdirectory(src/run)
add_subdirectory(src/train)
add_subdirectory(src/infer)
add_subdirectory(apps/toi)
if(TOI_BUILD_PYTHON)
  # Debian's interpreter (python3-numpy lives there); a python3 earlier on PATH may lack numpy.
  if(NOT DEFINED Python_EXECUTABLE AND EXISTS /usr/bin/python3)
    set(Python_EXECUTABLE /usr/bin/python3)
  endif()
  find_package(Python REQUIRED COMPONENTS Interpreter Development.Module)
  set(PYBIND11_FINDPYTHON ON)
  find_package(pybind11 CONFIG REQUIRED)
  add_subdirectory(python)
endif()
if(TOI_FUZZ)
  add_subdirectory(fuzz)
endif()
include(cmake/ToiInstall.cmake)

if(TOI_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  include(GoogleTest)
  add_subdirectory(tests)
endif()
if(TOI_BUILD_BENCH)
  find_package(benchmark REQUIRED)
  add_subdirectory(bench)
endif()
