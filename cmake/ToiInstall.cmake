# `cmake --install BUILD [--prefix P]`: the `toi` command, the module libraries, their headers
# (P/include/toi/<module>/*.h) and a CMake package (P/lib/cmake/toi: find_package(toi)); the
# Python module goes to P/${TOI_PYTHON_DIR}. `cpack -G DEB` in BUILD makes toi_<version>_amd64.deb
# of the same tree under /usr (docs/build.md).
include(CMakePackageConfigHelpers)

install(TARGETS toi RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
get_property(toi_libraries GLOBAL PROPERTY TOI_LIBRARIES)
install(TARGETS ${toi_libraries} toi_xgboost toi_gloo EXPORT toiTargets
        ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}/toi)
install(DIRECTORY ${CMAKE_SOURCE_DIR}/src/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/toi
        FILES_MATCHING PATTERN "*.h")
install(EXPORT toiTargets NAMESPACE toi:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/toi)
configure_package_config_file(${CMAKE_SOURCE_DIR}/cmake/toiConfig.cmake.in
  ${CMAKE_BINARY_DIR}/toiConfig.cmake INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/toi)
write_basic_package_version_file(${CMAKE_BINARY_DIR}/toiConfigVersion.cmake COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_BINARY_DIR}/toiConfig.cmake ${CMAKE_BINARY_DIR}/toiConfigVersion.cmake
        DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/toi)
install(FILES ${CMAKE_SOURCE_DIR}/README.md DESTINATION ${CMAKE_INSTALL_DOCDIR})
install(DIRECTORY ${CMAKE_SOURCE_DIR}/configs DESTINATION ${CMAKE_INSTALL_DATADIR}/toi)

# ---- the Debian package ---------------------------------------------------------------------
# Depends: computed by dpkg-shlibdeps from the libraries the binaries link (libtorch1.13,
# libopencv-*, libxgboost0, ...), plus the interpreter and numpy for `import toi`.
set(CPACK_GENERATOR DEB)
set(CPACK_PACKAGE_NAME toi)
set(CPACK_PACKAGE_VERSION ${PROJECT_VERSION})
set(CPACK_PACKAGE_CONTACT "toi maintainers <toi@localhost>")
set(CPACK_PACKAGE_DESCRIPTION_SUMMARY "On-road object importance estimation (TOI): the toi command, library and Python module")
set(CPACK_PACKAGING_INSTALL_PREFIX /usr)
set(CPACK_DEBIAN_FILE_NAME DEB-DEFAULT)  # toi_<version>_amd64.deb
set(CPACK_DEBIAN_PACKAGE_SECTION science)
set(CPACK_DEBIAN_PACKAGE_SHLIBDEPS ON)
set(CPACK_DEBIAN_PACKAGE_DEPENDS "python3 (>= 3.11), python3-numpy")
set(CPACK_DEBIAN_PACKAGE_SUGGESTS "libtorch-dev, libopencv-dev, libopencv-contrib-dev, nlohmann-json3-dev, libspdlog-dev, libyaml-cpp-dev, libxgboost-dev, libgloo-dev, libdnnl-dev")
include(CPack)
