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
