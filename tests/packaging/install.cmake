# `cmake --install` of the lol build BUILD_DIR into a fresh PREFIX, and what it put there: the
# headers, liblol.so with its SONAME link and name link, liblol.a, the CMake package, lol.pc and
# nothing else; an exported link interface that names only lol:: targets and what lolConfig.cmake
# finds with find_dependency; a lol.pc that names this prefix and that pkg-config reads.
#   SOURCE_DIR, BUILD_DIR, PREFIX, LIBDIR, INCLUDEDIR, VERSION, SOVERSION, PKG_CONFIG
include(${CMAKE_CURRENT_LIST_DIR}/common.cmake)

file(REMOVE_RECURSE ${PREFIX})
lol_run("install" ${CMAKE_COMMAND} --install ${BUILD_DIR} --prefix ${PREFIX})

# Every public header, in include/lol.
file(GLOB headers RELATIVE ${SOURCE_DIR} ${SOURCE_DIR}/include/lol/* ${SOURCE_DIR}/bindings/c/include/lol/*)
set(expected "")
foreach(header IN LISTS headers)
  get_filename_component(name ${header} NAME)
  list(APPEND expected ${INCLUDEDIR}/lol/${name})
endforeach()
set(cmake_dir ${LIBDIR}/cmake/lol)
list(APPEND expected
  ${LIBDIR}/liblol.so.${VERSION} ${LIBDIR}/liblol.so.${SOVERSION} ${LIBDIR}/liblol.so
  ${LIBDIR}/liblol.a ${LIBDIR}/pkgconfig/lol.pc
  ${cmake_dir}/lolConfig.cmake ${cmake_dir}/lolConfigVersion.cmake ${cmake_dir}/lolTargets.cmake)
foreach(file IN LISTS expected)
  if(NOT EXISTS ${PREFIX}/${file})
    message(FATAL_ERROR "not installed: ${file}")
  endif()
endforeach()

# Nothing else: only the build-type's lolTargets-<config>.cmake and the component xtensor's file.
file(GLOB_RECURSE installed RELATIVE ${PREFIX} LIST_DIRECTORIES false ${PREFIX}/*)
foreach(file IN LISTS installed)
  if(NOT file IN_LIST expected
     AND NOT file MATCHES "^${cmake_dir}/(lolTargets-[a-z]+|lolXtensorTargets)\\.cmake$")
    message(FATAL_ERROR "installed but not expected: ${file}")
  endif()
endforeach()

# The SONAME link and the name link.
foreach(link_target "liblol.so.${SOVERSION}:liblol.so.${VERSION}" "liblol.so:liblol.so.${SOVERSION}")
  string(REPLACE ":" ";" pair ${link_target})
  list(GET pair 0 link)
  list(GET pair 1 target)
  file(READ_SYMLINK ${PREFIX}/${LIBDIR}/${link} points_to)
  if(NOT points_to STREQUAL target)
    message(FATAL_ERROR "${link} -> ${points_to}, expected -> ${target}")
  endif()
endforeach()

# The exported link interface: lol:: targets, Threads::Threads (liblol.a's) and xtensor (the
# component's), the last two found by lolConfig.cmake. No xsimd, no xtl.
file(READ ${PREFIX}/${cmake_dir}/lolConfig.cmake config)
file(GLOB target_files ${PREFIX}/${cmake_dir}/lol*Targets*.cmake)
foreach(target_file IN LISTS target_files)
  file(READ ${target_file} text)
  if(text MATCHES "xsimd|xtl")
    message(FATAL_ERROR "${target_file} names xsimd or xtl")
  endif()
  string(REGEX MATCHALL "INTERFACE_LINK_LIBRARIES \"[^\"]*\"" links "${text}")
  foreach(link IN LISTS links)
    string(REGEX REPLACE "^INTERFACE_LINK_LIBRARIES \"|\"$" "" items "${link}")
    foreach(item IN LISTS items)
      if(item MATCHES "^lol::")
        continue()
      elseif(item STREQUAL "\\\$<LINK_ONLY:Threads::Threads>" AND config MATCHES "find_dependency\\(Threads\\)")
        continue()
      elseif(item STREQUAL "xtensor" AND config MATCHES "find_dependency\\(xtl\\)[^\n]*\n[^\n]*find_dependency\\(xtensor ")
        continue()
      endif()
      message(FATAL_ERROR "${target_file}: '${item}' in an exported link interface")
    endforeach()
  endforeach()
endforeach()

# lol.pc, read through pkg-config from where it was installed: its prefix is the one given to
# `cmake --install --prefix`, not the configure step's CMAKE_INSTALL_PREFIX.
set(ENV{PKG_CONFIG_PATH} ${PREFIX}/${LIBDIR}/pkgconfig)
lol_run("pkg-config --validate" ${PKG_CONFIG} --validate lol)
lol_run("pkg-config --modversion" ${PKG_CONFIG} --modversion lol)
string(STRIP "${lol_run_output}" pc_version)
if(NOT pc_version STREQUAL VERSION)
  message(FATAL_ERROR "lol.pc says version ${pc_version}, expected ${VERSION}")
endif()
foreach(variable_dir "prefix:." "libdir:${LIBDIR}" "includedir:${INCLUDEDIR}")
  string(REPLACE ":" ";" pair ${variable_dir})
  list(GET pair 0 variable)
  list(GET pair 1 dir)
  lol_run("pkg-config --variable=${variable}" ${PKG_CONFIG} --variable=${variable} lol)
  string(STRIP "${lol_run_output}" pc_dir)
  file(REAL_PATH ${pc_dir} pc_dir)
  file(REAL_PATH ${PREFIX}/${dir} expected_dir)
  if(NOT pc_dir STREQUAL expected_dir)
    message(FATAL_ERROR "lol.pc's ${variable} is ${pc_dir}, expected ${expected_dir}")
  endif()
endforeach()
lol_run("pkg-config --cflags --libs" ${PKG_CONFIG} --cflags --libs lol)
lol_run("pkg-config --static --libs" ${PKG_CONFIG} --static --libs lol)
message(STATUS "installed ${VERSION} into ${PREFIX}")
