# Packaging tests (docs/packaging.md), each a cmake -P script of this directory:
#   packaging.symbols            liblol.so exports only lol_* and namespace lol; its SONAME
#   packaging.install            cmake --install into prefix/ here, and what it installed
#   packaging.find_package.*     tests/consumer/{cxx,c} against that prefix (and the build tree)
#   packaging.pkg_config         tests/consumer/pkgconfig/Makefile against it, shared and static
#   packaging.add_subdirectory   tests/consumer/add_subdirectory builds lol from source
#   packaging.deb                cpack -G DEB, extracted, and consumers against it
find_program(LOL_NM nm REQUIRED)
find_program(LOL_READELF readelf REQUIRED)
find_program(LOL_CXXFILT c++filt REQUIRED)
find_program(LOL_MAKE make REQUIRED)
find_program(LOL_PKG_CONFIG pkg-config REQUIRED)
find_program(LOL_DPKG_DEB dpkg-deb REQUIRED)

set(script_dir ${CMAKE_CURRENT_SOURCE_DIR})
set(consumers ${PROJECT_SOURCE_DIR}/tests/consumer)
set(work ${CMAKE_CURRENT_BINARY_DIR})
set(prefix ${work}/prefix)
set(common
  -DGENERATOR=${CMAKE_GENERATOR} -DMAKE_PROGRAM=${CMAKE_MAKE_PROGRAM}
  -DC_COMPILER=${CMAKE_C_COMPILER} -DCXX_COMPILER=${CMAKE_CXX_COMPILER}
  -DCTEST=${CMAKE_CTEST_COMMAND} -DMAKE=${LOL_MAKE} -DREADELF=${LOL_READELF}
  -DSONAME=$<TARGET_SONAME_FILE_NAME:lol>)
if(TARGET lol_xtensor)
  set(xtensor ON)
else()
  set(xtensor OFF)
endif()

add_test(NAME packaging.symbols
  COMMAND ${CMAKE_COMMAND} ${common} -DLIBRARY=$<TARGET_FILE:lol>
    -DVERSION_HEADER=${PROJECT_SOURCE_DIR}/include/lol/version.h
    -DC_HEADER=${PROJECT_SOURCE_DIR}/bindings/c/include/lol/lol.h
    -DNM=${LOL_NM} -DCXXFILT=${LOL_CXXFILT} -P ${script_dir}/symbols.cmake)

add_test(NAME packaging.add_subdirectory
  COMMAND ${CMAKE_COMMAND} ${common} -DKIND=cmake -DSOURCE=${consumers}/add_subdirectory
    -DBINARY_DIR=${work}/add_subdirectory -DOPTIONS=-DLOL_SOURCE_DIR=${PROJECT_SOURCE_DIR}
    -P ${script_dir}/consumer.cmake)

if(NOT LOL_INSTALL)
  return()
endif()

# The build tree is a package too (lolConfig.cmake and the export() of lolTargets.cmake).
add_test(NAME packaging.find_package.build_tree
  COMMAND ${CMAKE_COMMAND} ${common} -DKIND=cmake -DSOURCE=${consumers}/cxx
    -DBINARY_DIR=${work}/build_tree "-DOPTIONS=-Dlol_DIR=${PROJECT_BINARY_DIR}|-DLOL_CONSUMER_XTENSOR=${xtensor}"
    -P ${script_dir}/consumer.cmake)

add_test(NAME packaging.install
  COMMAND ${CMAKE_COMMAND} ${common} -DSOURCE_DIR=${PROJECT_SOURCE_DIR}
    -DBUILD_DIR=${PROJECT_BINARY_DIR} -DPREFIX=${prefix} -DLIBDIR=${CMAKE_INSTALL_LIBDIR}
    -DINCLUDEDIR=${CMAKE_INSTALL_INCLUDEDIR} -DVERSION=${PROJECT_VERSION}
    -DSOVERSION=${lol_soversion} -DPKG_CONFIG=${LOL_PKG_CONFIG} -P ${script_dir}/install.cmake)
set_tests_properties(packaging.install PROPERTIES
  FIXTURES_SETUP lol_prefix RESOURCE_LOCK lol_install_manifest)

set(version ${PROJECT_VERSION_MAJOR}.${PROJECT_VERSION_MINOR})
math(EXPR next_minor "${PROJECT_VERSION_MINOR} + 1")
set(consumer_tests
  "find_package.cxx|cmake|cxx|-DCMAKE_PREFIX_PATH=${prefix}|-DLOL_CONSUMER_VERSION=${version}|-DLOL_CONSUMER_XTENSOR=${xtensor}"
  "find_package.c|cmake|c|-DCMAKE_PREFIX_PATH=${prefix}|-DLOL_CONSUMER_VERSION=${version}|-DLOL_CONSUMER_STATIC=ON")
foreach(spec IN LISTS consumer_tests)
  string(REPLACE "|" ";" spec "${spec}")
  list(POP_FRONT spec name kind source)
  list(JOIN spec "|" options)
  add_test(NAME packaging.${name}
    COMMAND ${CMAKE_COMMAND} ${common} -DKIND=${kind} -DSOURCE=${consumers}/${source}
      -DBINARY_DIR=${work}/${name} "-DOPTIONS=${options}" -P ${script_dir}/consumer.cmake)
  set_tests_properties(packaging.${name} PROPERTIES FIXTURES_REQUIRED lol_prefix)
endforeach()

# lolConfigVersion.cmake refuses a version lol is not compatible with (the next minor, while
# MAJOR is 0).
add_test(NAME packaging.find_package.incompatible_version
  COMMAND ${CMAKE_COMMAND} ${common} -DKIND=cmake -DSOURCE=${consumers}/c
    -DBINARY_DIR=${work}/incompatible_version
    "-DOPTIONS=-DCMAKE_PREFIX_PATH=${prefix}|-DLOL_CONSUMER_VERSION=${PROJECT_VERSION_MAJOR}.${next_minor}"
    "-DEXPECT_FAILURE=lolConfig.cmake, version: ${PROJECT_VERSION}"
    -P ${script_dir}/consumer.cmake)
set_tests_properties(packaging.find_package.incompatible_version PROPERTIES
  FIXTURES_REQUIRED lol_prefix)

add_test(NAME packaging.pkg_config
  COMMAND ${CMAKE_COMMAND} ${common} -DKIND=pkgconfig -DCONSUMERS=${consumers}
    -DBINARY_DIR=${work}/pkg_config -DPKG_CONFIG_DIR=${prefix}/${CMAKE_INSTALL_LIBDIR}/pkgconfig
    -P ${script_dir}/consumer.cmake)
set_tests_properties(packaging.pkg_config PROPERTIES FIXTURES_REQUIRED lol_prefix)

add_test(NAME packaging.deb
  COMMAND ${CMAKE_COMMAND} ${common} -DBUILD_DIR=${PROJECT_BINARY_DIR} -DBINARY_DIR=${work}/deb
    -DCONSUMERS=${consumers} -DVERSION=${PROJECT_VERSION} -DCPACK=${CMAKE_CPACK_COMMAND}
    -DDPKG_DEB=${LOL_DPKG_DEB} -DXTENSOR=${xtensor} -P ${script_dir}/deb.cmake)
set_tests_properties(packaging.deb PROPERTIES RESOURCE_LOCK lol_install_manifest)
