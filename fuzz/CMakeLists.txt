# libFuzzer targets of every parser (docs/reliability.md). Built only with -DTOI_FUZZ=ON and clang:
#   cmake -S . -B build-fuzz -G Ninja -DTOI_FUZZ=ON -DCMAKE_CXX_COMPILER=clang++ \
#         -DTOI_BUILD_TESTS=OFF -DTOI_BUILD_BENCH=OFF
#   cmake --build build-fuzz --target fuzz -j2      # then scripts/fuzz.sh
# The libraries under test are instrumented in this build folder (coverage + ASan + UBSan);
# LibTorch is never linked: only non-torch code is fuzzed (OpenCV, yaml-cpp and nlohmann_json
# are linked uninstrumented). Of the checkpoint reader, the container (zip index, CRC-32 checks,
# records: toi_model_format) is fuzzed; the unpickling of the tensors (LibTorch) is covered by
# the truncation and bit-flip sweeps of tests/reliability instead.
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "TOI_FUZZ=ON needs clang (libFuzzer): add -DCMAKE_CXX_COMPILER=clang++")
endif()

set(TOI_FUZZ_SANITIZERS address,undefined)
set(TOI_FUZZ_FLAGS -fsanitize=fuzzer-no-link,${TOI_FUZZ_SANITIZERS} -fno-sanitize-recover=all
    -fno-omit-frame-pointer -g)

# Instrument the code under test; anything else linking it in this folder gets the runtimes.
set(TOI_FUZZED_LIBRARIES toi_core toi_data toi_config toi_prep toi_model_format)
foreach(lib ${TOI_FUZZED_LIBRARIES})
  target_compile_options(${lib} PRIVATE ${TOI_FUZZ_FLAGS})
  target_link_options(${lib} INTERFACE -fsanitize=${TOI_FUZZ_SANITIZERS})
endforeach()

add_custom_target(fuzz)

# toi_fuzz_target(NAME [DEPS ...]): fuzz_NAME from fuzz_NAME.cpp (checks in checks.h).
function(toi_fuzz_target name)
  cmake_parse_arguments(ARG "" "" "DEPS" ${ARGN})
  add_executable(fuzz_${name} fuzz_${name}.cpp)
  target_include_directories(fuzz_${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_compile_options(fuzz_${name} PRIVATE ${TOI_FUZZ_FLAGS})
  target_link_options(fuzz_${name} PRIVATE -fsanitize=fuzzer,${TOI_FUZZ_SANITIZERS})
  target_link_libraries(fuzz_${name} PRIVATE toi_data toi_config ${ARG_DEPS} toi_warnings)
  add_dependencies(fuzz fuzz_${name})
endfunction()

toi_fuzz_target(toi)
toi_fuzz_target(ohnbar)
toi_fuzz_target(oxts)
toi_fuzz_target(timestamps)
toi_fuzz_target(kitti_tracking)
toi_fuzz_target(culane)
toi_fuzz_target(mot)
toi_fuzz_target(detections)
toi_fuzz_target(calibration)
toi_fuzz_target(yaw_csv)
toi_fuzz_target(rule_labels)
toi_fuzz_target(config)
toi_fuzz_target(manifest DEPS toi_prep)
toi_fuzz_target(checkpoint DEPS toi_model_format)
