# One GoogleTest binary per module (see cmake/ToiHelpers.cmake: toi_test); folders mirror src/.
add_subdirectory(core)
add_subdirectory(data)
add_subdirectory(track)
add_subdirectory(eval)
add_subdirectory(baselines)
add_subdirectory(synth)
add_subdirectory(detect)
add_subdirectory(prep)
add_subdirectory(model)
add_subdirectory(run)
add_subdirectory(train)
add_subdirectory(infer)
add_subdirectory(reliability)
if(TOI_BUILD_PYTHON)
  add_subdirectory(python)
endif()

# The installed tree and the Debian package (tests/install): `cmake --install` + a consumer of
# find_package(toi) (examples/cpp), and `cpack -G DEB` unpacked and checked.
add_test(NAME install_consumer COMMAND bash ${CMAKE_SOURCE_DIR}/tests/install/consumer_test.sh
         ${CMAKE_BINARY_DIR} ${CMAKE_SOURCE_DIR})
set_tests_properties(install_consumer PROPERTIES LABELS "unit;install" TIMEOUT 900 RESOURCE_LOCK install_tree)
add_test(NAME package_deb COMMAND bash ${CMAKE_SOURCE_DIR}/tests/install/package_test.sh
         ${CMAKE_BINARY_DIR} ${PROJECT_VERSION})
set_tests_properties(package_deb PROPERTIES LABELS "unit;install" TIMEOUT 900 RESOURCE_LOCK install_tree)

# Every command of the README's table once, as a user runs it, on a small synthetic set
# (tests/smoke/commands_test.sh): as is, and with oneDNN capped at AVX2, so that the AVX2 kernels
# run on an AVX-512 machine too (docs/build.md; the reverse cannot be forced).
if(NOT TOI_SANITIZE)
  add_test(NAME smoke_commands COMMAND bash ${CMAKE_SOURCE_DIR}/tests/smoke/commands_test.sh
           $<TARGET_FILE:toi> ${CMAKE_SOURCE_DIR})
  add_test(NAME smoke_commands_avx2 COMMAND bash ${CMAKE_SOURCE_DIR}/tests/smoke/commands_test.sh
           $<TARGET_FILE:toi> ${CMAKE_SOURCE_DIR})
  set_tests_properties(smoke_commands smoke_commands_avx2 PROPERTIES LABELS "unit;smoke" TIMEOUT 900)
  set_tests_properties(smoke_commands_avx2 PROPERTIES ENVIRONMENT "ONEDNN_MAX_CPU_ISA=AVX2")
endif()
