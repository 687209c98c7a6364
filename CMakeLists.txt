cmake_minimum_required(VERSION 3.18)
project(toi VERSION 0.1.0 LANGUAGES CXX)

# ---- options ---------------------------------------------------------------
option(TOI_BUILD_TESTS "Build the GoogleTest suites" ON)
option(TOI_BUILD_BENCH "Build the Google Benchmark programs" ON)
option(TOI_USE_PCH "Precompile the LibTorch headers (faster rebuilds)" ON)
option(TOI_WERROR "Treat warnings as errors" OFF)
option(TOI_SANITIZE "Build with AddressSanitizer + UndefinedBehaviorSanitizer" OFF)
option(TOI_FUZZ "Build the libFuzzer targets in fuzz/ (clang only)" OFF)
option(TOI_BUILD_PYTHON "Build the `toi` Python module (pybind11)" ON)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "" FORCE)
endif()

# ---- dependencies (all from Debian bookworm) --------------------------------
find_package(Torch REQUIRED)
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs video videoio optflow calib3d saliency)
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

# ---- modules: dependencies run one way ---------------------------------------
#   core  <- eval (std only)
#   core  <- data <- synth, prep (OpenCV, no LibTorch)
#   data  <- baselines (box-level baselines: std, nlohmann_json, XGBoost; no LibTorch, no OpenCV)
#   model (LibTorch, no OpenCV)
#   config (YAML <-> every module's config struct)
#   train, infer compose data + prep + model + eval;  apps/ only parse arguments.
add_subdirectory(src/core)
add_subdirectory(src/eval)
add_subdirectory(src/data)
add_subdirectory(src/baselines)
add_subdirectory(src/synth)
add_subdirectory(src/prep)
add_subdirectory(src/model)
add_subdirectory(src/config)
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
