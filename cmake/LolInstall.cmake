# Install rules: headers, the library, a CMake package (lol::lol) and a pkg-config file.
include(CMakePackageConfigHelpers)

install(TARGETS lol EXPORT lolTargets
  LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
  RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR}
  INCLUDES DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(DIRECTORY include/lol bindings/c/include/lol DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})

set(lol_cmake_dir ${CMAKE_INSTALL_LIBDIR}/cmake/lol)
install(EXPORT lolTargets NAMESPACE lol:: DESTINATION ${lol_cmake_dir})
configure_package_config_file(cmake/lolConfig.cmake.in ${PROJECT_BINARY_DIR}/lolConfig.cmake
  INSTALL_DESTINATION ${lol_cmake_dir})
write_basic_package_version_file(${PROJECT_BINARY_DIR}/lolConfigVersion.cmake
  COMPATIBILITY SameMinorVersion)
install(FILES ${PROJECT_BINARY_DIR}/lolConfig.cmake ${PROJECT_BINARY_DIR}/lolConfigVersion.cmake
  DESTINATION ${lol_cmake_dir})

configure_file(cmake/lol.pc.in ${PROJECT_BINARY_DIR}/lol.pc @ONLY)
install(FILES ${PROJECT_BINARY_DIR}/lol.pc DESTINATION ${CMAKE_INSTALL_LIBDIR}/pkgconfig)
