# The .deb: `cpack -G DEB` in the lol build BUILD_DIR, the package's control fields and files, and
# outside projects built and run against the package extracted into a directory (dpkg-deb -x; the
# system is left alone): find_package in C++ (with the component xtensor) and pkg-config (with
# the extracted directory as its sysroot).
#   BUILD_DIR, BINARY_DIR, CONSUMERS, VERSION, CPACK, DPKG_DEB, XTENSOR (ON/OFF), and common.cmake's variables
include(${CMAKE_CURRENT_LIST_DIR}/common.cmake)

file(REMOVE_RECURSE ${BINARY_DIR})
lol_run("cpack" ${CPACK} -G DEB --config ${BUILD_DIR}/CPackConfig.cmake -B ${BINARY_DIR}/package)
file(GLOB debs ${BINARY_DIR}/package/*.deb)
list(LENGTH debs count)
if(NOT count EQUAL 1)
  message(FATAL_ERROR "cpack wrote ${count} .deb files: ${debs}")
endif()
message(STATUS "package: ${debs}")

lol_run("control fields" ${DPKG_DEB} --field ${debs} Package Version Depends)
foreach(field "Package: lol" "Version: ${VERSION}" "Depends: [^\n]*libstdc\\+\\+6")
  if(NOT lol_run_output MATCHES "${field}")
    message(FATAL_ERROR "the package's control fields do not match '${field}'")
  endif()
endforeach()
lol_run("contents" ${DPKG_DEB} --contents ${debs})

set(root ${BINARY_DIR}/root)
lol_run("extract" ${DPKG_DEB} -x ${debs} ${root})
file(GLOB config ${root}/usr/lib/cmake/lol/lolConfig.cmake ${root}/usr/lib/*/cmake/lol/lolConfig.cmake)
file(GLOB pc ${root}/usr/lib/pkgconfig/lol.pc ${root}/usr/lib/*/pkgconfig/lol.pc)
if(NOT config OR NOT pc)
  message(FATAL_ERROR "the package has no lolConfig.cmake or lol.pc under /usr/lib")
endif()

lol_cmake_consumer(${CONSUMERS}/cxx ${BINARY_DIR}/cxx -DCMAKE_PREFIX_PATH=${root}/usr
  -DLOL_CONSUMER_XTENSOR=${XTENSOR})
# lol.pc names the package's prefix, /usr; pkg-config finds the extracted files through the
# sysroot.
file(STRINGS ${pc} pc_prefix REGEX "^prefix=")
if(NOT pc_prefix STREQUAL "prefix=/usr")
  message(FATAL_ERROR "the package's lol.pc says ${pc_prefix}, expected prefix=/usr")
endif()
get_filename_component(pc_dir ${pc} DIRECTORY)
lol_pkgconfig_consumer(${CONSUMERS} ${BINARY_DIR}/pkgconfig ${pc_dir} ${root})
