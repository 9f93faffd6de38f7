# Install rules (GNUInstallDirs): the headers, liblol.so and liblol.a, a CMake package (lol::lol,
# lol::lol_static, the component xtensor with lol::xtensor), a build-tree package, a pkg-config
# file (lol.pc), and a CPack .deb of all of it. docs/packaging.md says what goes where and why.
include(CMakePackageConfigHelpers)

# Components: lol_runtime is what a program linked with liblol.so needs at run time (the
# versioned liblol.so.X.Y.Z and its SONAME link); lol_development is everything else.
install(TARGETS lol lol_static EXPORT lolTargets
  LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
    COMPONENT lol_runtime NAMELINK_COMPONENT lol_development
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR} COMPONENT lol_development
  RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR} COMPONENT lol_runtime)
install(DIRECTORY include/lol bindings/c/include/lol
  DESTINATION ${CMAKE_INSTALL_INCLUDEDIR} COMPONENT lol_development)

# The CMake package: lolConfig.cmake, lolConfigVersion.cmake, lolTargets.cmake and, with xtensor,
# lolXtensorTargets.cmake (read only when the component xtensor is asked for).
set(lol_cmake_dir ${CMAKE_INSTALL_LIBDIR}/cmake/lol)
install(EXPORT lolTargets NAMESPACE lol:: DESTINATION ${lol_cmake_dir} COMPONENT lol_development)
export(EXPORT lolTargets NAMESPACE lol:: FILE ${PROJECT_BINARY_DIR}/lolTargets.cmake)
if(TARGET lol_xtensor)
  install(TARGETS lol_xtensor EXPORT lolXtensorTargets)
  install(EXPORT lolXtensorTargets NAMESPACE lol:: DESTINATION ${lol_cmake_dir}
    COMPONENT lol_development)
  export(EXPORT lolXtensorTargets NAMESPACE lol:: FILE ${PROJECT_BINARY_DIR}/lolXtensorTargets.cmake)
endif()
configure_package_config_file(cmake/lolConfig.cmake.in ${PROJECT_BINARY_DIR}/lolConfig.cmake
  INSTALL_DESTINATION ${lol_cmake_dir})
# The same rule as the SONAME: while MAJOR is 0 a minor release may break the API.
if(PROJECT_VERSION_MAJOR EQUAL 0)
  set(lol_compatibility SameMinorVersion)
else()
  set(lol_compatibility SameMajorVersion)
endif()
write_basic_package_version_file(${PROJECT_BINARY_DIR}/lolConfigVersion.cmake
  COMPATIBILITY ${lol_compatibility})
install(FILES ${PROJECT_BINARY_DIR}/lolConfig.cmake ${PROJECT_BINARY_DIR}/lolConfigVersion.cmake
  DESTINATION ${lol_cmake_dir} COMPONENT lol_development)

# lol.pc names the prefix of the install that writes it: CMAKE_INSTALL_PREFIX as the install
# step sees it, which is --prefix for `cmake --install --prefix`, and /usr under CPack (it stages
# through DESTDIR). A prefix fixed at configure time would be wrong for both.
set(LOL_INSTALL_PREFIX "@LOL_INSTALL_PREFIX@")  # left for the install step to fill in
foreach(dir LIBDIR INCLUDEDIR)
  if(IS_ABSOLUTE "${CMAKE_INSTALL_${dir}}")
    set(lol_pc_${dir} "${CMAKE_INSTALL_${dir}}")
  else()
    set(lol_pc_${dir} "\${prefix}/${CMAKE_INSTALL_${dir}}")
  endif()
endforeach()
# liblol.a is C++: a static link from C needs the C++ standard library, the maths library and
# threads.
include(CheckCXXSymbolExists)
check_cxx_symbol_exists(_LIBCPP_VERSION cstddef lol_uses_libcxx)
if(lol_uses_libcxx)
  set(lol_pc_libs_private "-pthread -lc++ -lm")
else()
  set(lol_pc_libs_private "-pthread -lstdc++ -lm")
endif()
configure_file(cmake/lol.pc.in ${PROJECT_BINARY_DIR}/lol.pc.in @ONLY)
if(IS_ABSOLUTE "${CMAKE_INSTALL_LIBDIR}")
  set(lol_pc_destination "${CMAKE_INSTALL_LIBDIR}/pkgconfig")
else()
  set(lol_pc_destination "\${CMAKE_INSTALL_PREFIX}/${CMAKE_INSTALL_LIBDIR}/pkgconfig")
endif()
install(CODE "
  file(READ \"${PROJECT_BINARY_DIR}/lol.pc.in\" lol_pc)
  string(REPLACE \"@LOL_INSTALL_PREFIX@\" \"\${CMAKE_INSTALL_PREFIX}\" lol_pc \"\${lol_pc}\")
  file(WRITE \"${PROJECT_BINARY_DIR}/pkgconfig/lol.pc\" \"\${lol_pc}\")
  file(INSTALL DESTINATION \"${lol_pc_destination}\" TYPE FILE
       FILES \"${PROJECT_BINARY_DIR}/pkgconfig/lol.pc\")
  " COMPONENT lol_development)

# CPack: `cpack -G DEB` in the build directory writes lol_X.Y.Z_<arch>.deb, every component in one
# package installed under /usr (the .deb's shlibs file and ldconfig triggers included).
set(CPACK_PACKAGE_NAME lol)
set(CPACK_PACKAGE_VENDOR "lol")
set(CPACK_PACKAGE_CONTACT "lol maintainers <lol@localhost>")
set(CPACK_PACKAGE_DESCRIPTION_SUMMARY "${PROJECT_DESCRIPTION}")
set(CPACK_PACKAGE_DESCRIPTION
  "C++17 library with a C ABI: the Lieb-Robinson locality loss, its gradient and its estimators, \
with SIMD kernels chosen at run time. Headers, liblol.so, liblol.a, the CMake package (lol::lol, \
lol::lol_static, component xtensor) and lol.pc.")
set(CPACK_GENERATOR DEB)
set(CPACK_DEBIAN_FILE_NAME DEB-DEFAULT)
set(CPACK_DEBIAN_PACKAGE_SECTION libdevel)
set(CPACK_DEBIAN_PACKAGE_SHLIBDEPS ON)
set(CPACK_DEBIAN_PACKAGE_GENERATE_SHLIBS ON)
set(CPACK_DEBIAN_PACKAGE_SUGGESTS "cmake, pkgconf, libxtensor-dev (>= ${lol_xtensor_min_version})")
set(CPACK_SOURCE_IGNORE_FILES "/\\\\.git/" "/build/" "/report/" "__pycache__")
include(CPack)
